#pragma once
/// Where images come from: one interface for dataset folders, video files, V4L2 devices,
/// network streams and the simulator's renderer. No LCM here: evp-slam-run and tests use
/// sources directly.

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

namespace evp::camera {

/// A source cannot be opened at all (missing folder, no device, bad URL).
class SourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One captured image.
struct SourceFrame {
  cv::Mat image;          ///< 8-bit, 1 (gray) or 3 (BGR) channels, as the source delivers it
  int64_t utime = 0;      ///< capture time, microseconds (dataset time for datasets)
  int64_t index = 0;      ///< 0-based position in the source
  std::string name;       ///< file name or description, for messages
};

/// Result of asking a source for its next image.
enum class SourceStatus {
  kOk,     ///< `frame` holds an image
  kSkip,   ///< this item was bad (corrupt file, ...): `error` says why; ask again
  kEnd,    ///< no more images
  kError,  ///< the source failed for good (device vanished): `error` says why
};

/// A stream of images. Not thread-safe: one thread pulls.
class ImageSource {
 public:
  virtual ~ImageSource() = default;
  /// Next image, or why there is none. Never throws for bad items.
  virtual SourceStatus Next(SourceFrame* frame, std::string* error) = 0;
  /// Human-readable description ("kitti folder /x (160 images)").
  virtual std::string Describe() const = 0;
  /// The source's own frame rate, Hz; 0 if unknown.
  virtual double NominalFps() const { return 0.0; }
  /// Number of images if known in advance, else -1.
  virtual int64_t Size() const { return -1; }
};

}  // namespace evp::camera
