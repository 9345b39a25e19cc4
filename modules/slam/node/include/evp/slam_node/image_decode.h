#pragma once
/// Turns an image_t into an 8-bit OpenCV image, with a reason when it cannot.

#include <opencv2/core.hpp>

#include <string>

#include "evp/image_t.hpp"

namespace evp::slam_node {

/// Decodes RAW (honouring row_stride) or JPEG payloads into gray (CV_8UC1) or BGR (CV_8UC3;
/// RGB is swapped to BGR). Returns an empty Mat and sets `why` ("corrupt_jpeg",
/// "size_mismatch", ...) if the payload is unusable. Never throws.
cv::Mat DecodeImageMessage(const evp::image_t& msg, std::string* why);

}  // namespace evp::slam_node
