# Benchmarks (built only in full builds: the top-level CMakeLists adds bench/ without EVP_ONLY).
# camera_bench.sh runs evp-camera and evp_lcm_latency_bench; run-all runs evp-camera, evp-slam
# and evp_slam_latency_bench for the IMAGE -> POSE latency.
if(TARGET evp_camera_node)
  evp_add_app(evp_lcm_latency_bench SOURCES lcm_latency_bench.cc LINKS evp_camera_node)
endif()
evp_add_app(evp_slam_latency_bench SOURCES slam_latency_bench.cc LINKS evp_lcmtypes evp_common)
if(TARGET evp_slam AND TARGET evp_render)
  evp_add_app(evp_host_reference_bench SOURCES host_reference_bench.cc
    LINKS evp_slam evp_render evp_common)
endif()
