evp_add_test(camera_sim_test SOURCES sim_source_test.cc LINKS evp_camera_gt)
