#pragma once
// Internal: the BRIEF test pattern of the ORB extractor.

#include <opencv2/core/types.hpp>
#include <vector>

namespace evp::slam::internal {

/// 2 * `num_tests` sampling offsets (pairs: point 2i vs point 2i+1) in a patch of diameter
/// `patch_size`, drawn once from an isotropic Gaussian (BRIEF's G II, sigma = patch_size / 5)
/// with a fixed seed and a portable generator, clipped to |x|, |y| <= patch_size / 2 - 2, with
/// no degenerate (identical) pairs and no repeated pairs. Same output on every platform.
std::vector<cv::Point2f> MakeBriefPattern(int patch_size, int num_tests);

}  // namespace evp::slam::internal
