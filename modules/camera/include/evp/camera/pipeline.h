#pragma once
/// What the camera does to each image before publishing it: resize, colour conversion,
/// compression; and the pacing of a stream. No LCM here.

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "evp/common/options.h"

namespace evp::camera {

/// Pixel layout and compression codes; the values are those of evp::image_t (PIXEL_*,
/// COMPRESSION_*), so a node copies them into the message as they are.
enum class PixelFormat : int8_t { kGray8 = 1, kBgr8 = 2, kRgb8 = 3 };
enum class Compression : int8_t { kRaw = 0, kJpeg = 1 };

/// Output image settings.
struct ImageOptions {
  int width = 640;    ///< output width, pixels; 0 (with height 0) = keep the source size
  int height = 380;   ///< output height, pixels
  std::string colour = "gray";        ///< gray | bgr | rgb (rgb only with raw)
  std::string compression = "jpeg";   ///< jpeg | raw
  int jpeg_quality = 90;              ///< 1..100

  template <class V>
  void Fields(V& v) {
    v("width", width, "px, 0 = source size");
    v("height", height, "px, 0 = source size");
    v("colour", colour, "gray|bgr|rgb");
    v("compression", compression, "jpeg|raw");
    v("jpeg_quality", jpeg_quality, "1..100");
  }
  void Check() const;

  PixelFormat pixel_format() const;
  Compression compression_code() const;
};

/// Parses/prints the option strings of ImageOptions (throw ConfigError on unknown names).
PixelFormat ParseColour(const std::string& colour);
std::string ColourName(PixelFormat f);
Compression ParseCompression(const std::string& compression);
std::string CompressionName(Compression c);

/// One processed image, ready to be copied into an evp::image_t.
struct EncodedImage {
  int width = 0;
  int height = 0;
  int row_stride = 0;   ///< bytes per row for kRaw, 0 for kJpeg
  PixelFormat pixel_format = PixelFormat::kGray8;
  Compression compression = Compression::kJpeg;
  std::vector<uint8_t> data;  ///< RAW rows, or one JPEG stream
};

/// Resizes, converts and compresses images. Not thread-safe; Configure between Process calls.
class ImagePipeline {
 public:
  /// Throws ConfigError if options.Check() fails.
  explicit ImagePipeline(const ImageOptions& options);
  /// Replaces the settings (checked first: on ConfigError the old ones stay).
  void Configure(const ImageOptions& options);
  const ImageOptions& options() const { return options_; }

  /// Processes an 8-bit gray or BGR image. False (with `error`) if it cannot (empty input,
  /// encoder failure).
  bool Process(const cv::Mat& input, EncodedImage* out, std::string* error);

 private:
  ImageOptions options_;
  cv::Mat resized_;
  cv::Mat converted_;
  std::vector<int> jpeg_params_;
};

/// Decodes an EncodedImage back to a cv::Mat (gray, BGR or RGB as its pixel_format says);
/// empty on failure. For tests and consumers of image_t.
cv::Mat DecodeImage(const EncodedImage& image);

/// Paces a loop at a rate: Wait() returns when the next frame is due. fps <= 0 = as fast as
/// possible (never waits). A late frame does not make the following ones hurry.
class Pacer {
 public:
  explicit Pacer(double fps = 0.0) { SetRate(fps); }
  void SetRate(double fps);
  double rate() const { return fps_; }
  /// Microseconds (monotonic) to wait until the next frame is due, and books that slot;
  /// 0 if it is due now.
  int64_t NextDelayUs(int64_t now_monotonic_us);

 private:
  double fps_ = 0.0;
  int64_t period_us_ = 0;
  int64_t next_due_us_ = -1;
};

}  // namespace evp::camera
