evp_add_test(camera_test
  SOURCES sources_test.cc pipeline_test.cc camera_node_test.cc
  LINKS evp_camera_node)
if(TARGET evp_render_flight)
  target_compile_definitions(camera_test PRIVATE EVP_CAMERA_HAS_SIM)
endif()
evp_add_test(camera_app_test SOURCES camera_app_test.cc LINKS ${OpenCV_LIBS})
add_dependencies(camera_app_test evp-camera)
evp_add_test(camera_multicast_test SOURCES camera_multicast_test.cc
  LINKS evp_camera_node evp_test_support LABELS netns TIMEOUT 120)

# evp-spy (lcm-spy with our types) under Xvfb decodes an IMAGE message: tools/check-evp-spy.
# Skipped (77) when not root or without xvfb-run/xdotool/ImageMagick.
find_program(XVFB_RUN xvfb-run)
if(XVFB_RUN AND Java_JAVAC_EXECUTABLE)
  add_test(NAME evp_spy_check
    COMMAND ${CMAKE_SOURCE_DIR}/tools/check-evp-spy --build ${CMAKE_BINARY_DIR}
            --out ${CMAKE_BINARY_DIR}/evp-spy-check.png)
  set_tests_properties(evp_spy_check PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 LABELS "netns;gui")
endif()
evp_add_test(camera_stream_test SOURCES camera_stream_test.cc
  LINKS evp_camera_node evp_test_support LABELS netns TIMEOUT 120)
# RTSP against a real GStreamer RTSP server (tests/support/rtsp_server.py); skips without it.
evp_add_test(camera_rtsp_test SOURCES camera_rtsp_test.cc
  LINKS evp_camera_node evp_test_support LABELS netns TIMEOUT 120)
