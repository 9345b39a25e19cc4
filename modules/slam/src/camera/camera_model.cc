#include "evp/slam/camera/camera_model.h"

namespace evp::slam {

void CameraModel::UndistortKeyPoints(const std::vector<cv::KeyPoint>& keypoints,
                                     std::vector<cv::KeyPoint>* undistorted) const {
  std::vector<cv::Point2f> points(keypoints.size());
  for (std::size_t i = 0; i < keypoints.size(); ++i) points[i] = keypoints[i].pt;
  UndistortPoints(points, &points);
  *undistorted = keypoints;
  for (std::size_t i = 0; i < keypoints.size(); ++i) (*undistorted)[i].pt = points[i];
}

}  // namespace evp::slam
