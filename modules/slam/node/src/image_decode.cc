#include "evp/slam_node/image_decode.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace evp::slam_node {

cv::Mat DecodeImageMessage(const evp::image_t& msg, std::string* why) {
  try {
    const int channels = msg.pixel_format == evp::image_t::PIXEL_GRAY8 ? 1 : 3;
    cv::Mat out;
    if (msg.compression == evp::image_t::COMPRESSION_RAW) {
      const cv::Mat view(msg.height, msg.width, channels == 1 ? CV_8UC1 : CV_8UC3,
                         const_cast<uint8_t*>(msg.data.data()),
                         static_cast<std::size_t>(msg.row_stride));
      out = view.clone();
    } else if (msg.compression == evp::image_t::COMPRESSION_JPEG) {
      const cv::Mat buf(1, static_cast<int>(msg.data.size()), CV_8UC1,
                        const_cast<uint8_t*>(msg.data.data()));
      out = cv::imdecode(buf, channels == 1 ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
      if (out.empty()) {
        *why = "corrupt_jpeg";
        return {};
      }
      if (out.cols != msg.width || out.rows != msg.height) {
        *why = "size_mismatch";
        return {};
      }
      return out;  // imdecode gives BGR already
    } else {
      *why = "bad_compression";
      return {};
    }
    if (msg.pixel_format == evp::image_t::PIXEL_RGB8) cv::cvtColor(out, out, cv::COLOR_RGB2BGR);
    return out;
  } catch (const cv::Exception& e) {
    *why = "decode_error";
    return {};
  }
}

}  // namespace evp::slam_node
