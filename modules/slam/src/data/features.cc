#include "evp/slam/data/features.h"

namespace evp::slam {

Features::Features(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors, ScaleLevels scales,
                   PinholeIntrinsics intrinsics, ImageBounds bounds)
    : keypoints_(std::move(keypoints)),
      descriptors_(std::move(descriptors)),
      scales_(std::move(scales)),
      intrinsics_(intrinsics),
      bounds_(bounds),
      grid_(bounds) {
  grid_.Assign(keypoints_);
}

}  // namespace evp::slam
