# evp_slam: the SLAM core (camera, feature, match, solve, optimize, data, module, system).
# Pure algorithms: no LCM, no files except settings loading.
file(GLOB_RECURSE EVP_SLAM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
evp_add_library(evp_slam SOURCES ${EVP_SLAM_SOURCES}
  LINKS evp_common Eigen3::Eigen ${OpenCV_LIBS} Ceres::ceres Threads::Threads)
# The bag-of-words vocabulary shipped in the source tree (place/place_options.h).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/place/place_options.cc PROPERTIES
  COMPILE_DEFINITIONS "EVP_SLAM_DEFAULT_VOCABULARY=\"${CMAKE_CURRENT_SOURCE_DIR}/vocabulary/orb_k10_l4.evpvoc\"")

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

# evp-vocab-train: trains the bag-of-words vocabulary (place recognition) on image folders.
evp_add_app(evp-vocab-train SOURCES apps/evp_vocab_train.cc LINKS evp_slam)
