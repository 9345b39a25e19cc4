evp_add_test(camera_test
  SOURCES sources_test.cc pipeline_test.cc camera_node_test.cc
  LINKS evp_camera_node)
evp_add_test(camera_app_test SOURCES camera_app_test.cc LINKS ${OpenCV_LIBS})
add_dependencies(camera_app_test evp-camera)
evp_add_test(camera_multicast_test SOURCES camera_multicast_test.cc
  LINKS evp_camera_node evp_test_support LABELS netns TIMEOUT 120)
