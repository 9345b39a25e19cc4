evp_add_test(render_test SOURCES renderer_test.cc ground_texture_test.cc flight_path_test.cc
  LINKS evp_render)
evp_add_test(render_flight_test SOURCES render_flight_test.cc LINKS evp_render_flight)
