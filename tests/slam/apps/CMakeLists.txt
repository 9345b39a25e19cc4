# evp-slam-run (modules/slam/apps) through its runner library.
if(TARGET evp_slam_runner AND TARGET evp_render)
  evp_add_test(slam_run_lcmlog_test SOURCES slam_run_lcmlog_test.cc
    LINKS evp_slam_runner evp_render evp_lcmtypes evp_test_support)
endif()
