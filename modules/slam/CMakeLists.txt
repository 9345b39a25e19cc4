# evp_slam: the SLAM core (camera, feature, match, solve, optimize, data, module, system).
# Pure algorithms: no LCM, no files except settings loading.
file(GLOB_RECURSE EVP_SLAM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
evp_add_library(evp_slam SOURCES ${EVP_SLAM_SOURCES}
  LINKS evp_common Eigen3::Eigen ${OpenCV_LIBS} Ceres::ceres Threads::Threads)

# The LCM node and evp-slam (needs the transport module).
if(TARGET evp_transport)
  add_subdirectory(node)
endif()

# The offline runner: a small library (so tests can run it) and a thin main. It reads LCM logs
# with the node's image decoding and telemetry conversion.
if(TARGET evp_camera AND TARGET evp_slam_node)
  add_library(evp_slam_runner STATIC apps/slam_runner.cc apps/lcmlog_source.cc)
  target_include_directories(evp_slam_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/apps)
  target_link_libraries(evp_slam_runner PUBLIC evp_slam evp_camera PRIVATE evp_slam_node evp_warnings)
  evp_add_app(evp-slam-run SOURCES apps/evp_slam_run.cc LINKS evp_slam_runner)
endif()
