// Resize, colour conversion, JPEG; pacing.
#include "evp/camera/pipeline.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace evp::camera {

PixelFormat ParseColour(const std::string& colour) {
  if (colour == "gray") return PixelFormat::kGray8;
  if (colour == "bgr") return PixelFormat::kBgr8;
  if (colour == "rgb") return PixelFormat::kRgb8;
  throw ConfigError("invalid option: colour '" + colour + "' is not gray|bgr|rgb");
}

std::string ColourName(PixelFormat f) {
  switch (f) {
    case PixelFormat::kGray8: return "gray";
    case PixelFormat::kBgr8: return "bgr";
    case PixelFormat::kRgb8: return "rgb";
  }
  return "?";
}

Compression ParseCompression(const std::string& compression) {
  if (compression == "jpeg") return Compression::kJpeg;
  if (compression == "raw") return Compression::kRaw;
  throw ConfigError("invalid option: compression '" + compression + "' is not jpeg|raw");
}

std::string CompressionName(Compression c) { return c == Compression::kJpeg ? "jpeg" : "raw"; }

void ImageOptions::Check() const {
  EVP_CONFIG_CHECK((width == 0) == (height == 0), "image.width and image.height: both 0 or both > 0");
  EVP_CONFIG_CHECK(width >= 0 && height >= 0 && width <= 8192 && height <= 8192,
                   "image.width/height must be in 0..8192");
  const PixelFormat f = ParseColour(colour);
  const Compression c = ParseCompression(compression);
  EVP_CONFIG_CHECK(!(f == PixelFormat::kRgb8 && c == Compression::kJpeg),
                   "image.colour rgb needs compression raw (JPEG decoders give BGR)");
  EVP_CONFIG_CHECK(jpeg_quality >= 1 && jpeg_quality <= 100, "image.jpeg_quality must be 1..100");
}

PixelFormat ImageOptions::pixel_format() const { return ParseColour(colour); }
Compression ImageOptions::compression_code() const { return ParseCompression(compression); }

ImagePipeline::ImagePipeline(const ImageOptions& options) { Configure(options); }

void ImagePipeline::Configure(const ImageOptions& options) {
  options.Check();
  options_ = options;
  jpeg_params_ = {cv::IMWRITE_JPEG_QUALITY, options_.jpeg_quality};
}

bool ImagePipeline::Process(const cv::Mat& input, EncodedImage* out, std::string* error) {
  if (input.empty() || input.depth() != CV_8U || (input.channels() != 1 && input.channels() != 3)) {
    *error = "input is not an 8-bit gray or BGR image";
    return false;
  }
  const PixelFormat format = options_.pixel_format();
  const Compression compression = options_.compression_code();
  // Convert colour first when it shrinks the data (to gray), after resizing otherwise.
  const cv::Mat* img = &input;
  if (format == PixelFormat::kGray8 && input.channels() == 3) {
    cv::cvtColor(input, converted_, cv::COLOR_BGR2GRAY);
    img = &converted_;
  }
  if (options_.width > 0 && (img->cols != options_.width || img->rows != options_.height)) {
    const bool shrink = options_.width < img->cols && options_.height < img->rows;
    cv::resize(*img, resized_, cv::Size(options_.width, options_.height), 0, 0,
               shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
    img = &resized_;
  }
  if (format != PixelFormat::kGray8 && img->channels() == 1) {
    cv::cvtColor(*img, converted_, format == PixelFormat::kRgb8 ? cv::COLOR_GRAY2RGB : cv::COLOR_GRAY2BGR);
    img = &converted_;
  } else if (format == PixelFormat::kRgb8) {
    cv::cvtColor(*img, converted_, cv::COLOR_BGR2RGB);
    img = &converted_;
  }
  out->width = img->cols;
  out->height = img->rows;
  out->pixel_format = format;
  out->compression = compression;
  if (compression == Compression::kJpeg) {
    out->row_stride = 0;
    try {
      if (!cv::imencode(".jpg", *img, out->data, jpeg_params_)) {
        *error = "JPEG encoder failed";
        return false;
      }
    } catch (const cv::Exception& e) {
      *error = std::string("JPEG encoder failed: ") + e.what();
      return false;
    }
  } else {
    const int row_bytes = img->cols * img->channels();
    out->row_stride = row_bytes;
    out->data.resize(static_cast<std::size_t>(row_bytes) * img->rows);
    for (int r = 0; r < img->rows; ++r) {
      std::copy(img->ptr<uint8_t>(r), img->ptr<uint8_t>(r) + row_bytes,
                out->data.data() + static_cast<std::size_t>(r) * row_bytes);
    }
  }
  return true;
}

cv::Mat DecodeImage(const EncodedImage& image) {
  const int channels = image.pixel_format == PixelFormat::kGray8 ? 1 : 3;
  if (image.compression == Compression::kJpeg) {
    cv::Mat m = cv::imdecode(image.data, channels == 1 ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
    if (!m.empty() && image.pixel_format == PixelFormat::kRgb8) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
    return m;
  }
  if (image.width <= 0 || image.height <= 0 || image.row_stride < image.width * channels ||
      image.data.size() < static_cast<std::size_t>(image.row_stride) * image.height) {
    return {};
  }
  return cv::Mat(image.height, image.width, CV_8UC(channels),
                 const_cast<uint8_t*>(image.data.data()), image.row_stride)
      .clone();
}

void Pacer::SetRate(double fps) {
  fps_ = fps > 0 ? fps : 0.0;
  period_us_ = fps_ > 0 ? static_cast<int64_t>(std::llround(1e6 / fps_)) : 0;
  next_due_us_ = -1;
}

int64_t Pacer::NextDelayUs(int64_t now) {
  if (period_us_ == 0) return 0;
  if (next_due_us_ < 0 || next_due_us_ < now - period_us_) {
    // First frame, or more than a period late: restart the schedule now.
    next_due_us_ = now + period_us_;
    return 0;
  }
  const int64_t due = next_due_us_;
  next_due_us_ += period_us_;
  return due > now ? due - now : 0;
}

}  // namespace evp::camera
