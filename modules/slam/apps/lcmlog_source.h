#pragma once
/// Images and telemetry from an EVP LCM log (lcm-logger / evp-record files) for evp-slam-run.
///
///   LcmLogSource src({.path = "logs/sim.lcm.00"});   // throws camera::SourceError
///   for (const auto& t : src.telemetry()) slam.AddTelemetry(t);   // (by time, see the runner)
///   while (src.Next(&frame, &why) == camera::SourceStatus::kOk) slam.TrackImage(...);
///
/// The log is read twice: the constructor collects every TELEMETRY sample and counts the
/// images; Next() then streams the IMAGE events in log order, decoding JPEG or raw payloads.
/// An IMAGE event that does not decode (truncated message, corrupt JPEG, wrong size) is a
/// kSkip with the reason, counted; a log damaged mid-event ends the stream after the damage.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "evp/camera/image_source.h"
#include "evp/common/counters.h"
#include "evp/slam/system/world_alignment.h"

namespace lcm {
class LogFile;
}

namespace evp::slam {

/// Which log and channels to read.
struct LcmLogSourceOptions {
  std::string path;                          ///< the log file
  std::string image_channel = "IMAGE";       ///< exact channel name (e.g. "IMAGE/d2")
  std::string telemetry_channel = "TELEMETRY";  ///< "" = ignore telemetry
};

/// True if `path` is a regular file starting with the LCM log event magic.
bool LooksLikeLcmLog(const std::string& path);

/// See the file comment.
class LcmLogSource : public camera::ImageSource {
 public:
  /// Opens the log and reads its telemetry. Throws camera::SourceError if it cannot be opened,
  /// is not an LCM log, or holds no event on the image channel.
  explicit LcmLogSource(const LcmLogSourceOptions& options);
  ~LcmLogSource() override;

  camera::SourceStatus Next(camera::SourceFrame* frame, std::string* error) override;
  std::string Describe() const override;
  int64_t Size() const override { return images_; }

  /// Every decodable TELEMETRY sample with a finite unit attitude, in log order.
  const std::vector<Telemetry>& telemetry() const { return telemetry_; }
  /// "image.undecodable", "image.corrupt_jpeg", "telemetry.undecodable", ... by reason.
  const Counters& counters() const { return counters_; }

 private:
  LcmLogSourceOptions options_;
  std::unique_ptr<lcm::LogFile> log_;
  std::vector<Telemetry> telemetry_;
  int64_t images_ = 0;
  int64_t next_index_ = 0;
  Counters counters_;
};

}  // namespace evp::slam
