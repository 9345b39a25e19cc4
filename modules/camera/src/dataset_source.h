#pragma once
// Private: the dataset-folder source and helpers shared by the source implementations.

#include <cstdint>
#include <string>
#include <vector>

#include "evp/camera/image_source.h"
#include "evp/camera/sources.h"

namespace evp::camera {

/// Seconds to microseconds, rounded.
int64_t SecondsToUsRounded(double s);

/// Converts a decoded image to 8-bit gray or BGR; false if it cannot (2-channel, float).
bool To8Bit(cv::Mat* img);

/// Images listed by ListDataset(), read one by one. A file that is missing or does not decode
/// is kSkip with the reason; the listing goes on. When looping, time continues: each pass adds
/// the sequence span plus one mean frame interval, so utime never goes backwards.
class DatasetSource : public ImageSource {
 public:
  DatasetSource(std::string dir, std::string layout, std::vector<DatasetEntry> entries, bool loop);
  SourceStatus Next(SourceFrame* frame, std::string* error) override;
  std::string Describe() const override;
  double NominalFps() const override { return nominal_fps_; }
  int64_t Size() const override { return static_cast<int64_t>(entries_.size()); }

 private:
  std::string dir_;
  std::string layout_;
  std::vector<DatasetEntry> entries_;
  bool loop_;
  double nominal_fps_ = 0.0;
  int64_t loop_span_us_ = 0;
  std::size_t next_ = 0;
  int64_t loops_ = 0;
  std::vector<char> buffer_;
};

}  // namespace evp::camera
