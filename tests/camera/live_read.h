#pragma once
// Test helper: read a live source (HTTP MJPEG, RTSP) until it stops, checking every frame.

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "evp/camera/sources.h"
#include "evp/common/time.h"

namespace evp::test {

/// What ReadUntilStopped saw.
struct LiveRead {
  int frames_ok = 0;                         ///< frames read (kOk)
  camera::SourceStatus last = camera::SourceStatus::kOk;     ///< the status that ended the loop
  std::string why;                           ///< its reason
};

/// Calls Next() up to `max_calls` times until a status other than kOk/kSkip; every frame must
/// be width x height and stamped with wall time at capture (not before the call started).
inline LiveRead ReadUntilStopped(camera::ImageSource* source, int max_calls, int width, int height) {
  LiveRead r;
  camera::SourceFrame f;
  const int64_t t0 = WallTimeUs();
  for (int i = 0; i < max_calls; ++i) {
    r.last = source->Next(&f, &r.why);
    if (r.last == camera::SourceStatus::kOk) {
      ++r.frames_ok;
      EXPECT_EQ(f.image.cols, width);
      EXPECT_EQ(f.image.rows, height);
      EXPECT_GE(f.utime, t0);  // live sources are stamped with wall time at capture
    } else if (r.last != camera::SourceStatus::kSkip) {
      break;
    }
  }
  return r;
}

}  // namespace evp::test
