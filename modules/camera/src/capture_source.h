#pragma once
// Private: sources read through cv::VideoCapture.

#include <memory>
#include <string>

#include "evp/camera/image_source.h"
#include "evp/camera/sources.h"

namespace cv {
class VideoCapture;
}

namespace evp::camera {

/// A video file (dataset-like: utime from the frame position and the file's frame rate,
/// kEnd at the end or looping), a V4L2 device or a network stream (utime = wall time at capture;
/// max_read_failures failed reads in a row, or a vanished device node, is kError).
class CaptureSource : public ImageSource {
 public:
  enum class Kind { kVideo, kDevice, kStream };
  /// Throws SourceError if it cannot open.
  CaptureSource(Kind kind, const SourceOptions& options);
  ~CaptureSource() override;
  SourceStatus Next(SourceFrame* frame, std::string* error) override;
  std::string Describe() const override;
  double NominalFps() const override { return fps_; }
  int64_t Size() const override { return frame_count_; }

 private:
  void Open();

  Kind kind_;
  SourceOptions options_;
  std::string device_path_;
  std::unique_ptr<cv::VideoCapture> cap_;
  double fps_ = 0.0;
  int64_t frame_count_ = -1;
  int64_t position_ = 0;
  int64_t loop_offset_us_ = 0;
  int failures_ = 0;
};

}  // namespace evp::camera
