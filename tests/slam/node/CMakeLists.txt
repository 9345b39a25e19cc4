evp_add_test(slam_node_test SOURCES slam_node_test.cc
  LINKS evp_slam_node evp_render evp_test_support TIMEOUT 600)
