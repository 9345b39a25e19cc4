# evp_slam: the SLAM core (camera, feature, match, solve, optimize, data, module, system).
# Pure algorithms: no LCM, no files except settings loading.
file(GLOB_RECURSE EVP_SLAM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
evp_add_library(evp_slam SOURCES ${EVP_SLAM_SOURCES}
  LINKS evp_common Eigen3::Eigen ${OpenCV_LIBS} Ceres::ceres Threads::Threads)
