# The viewer's model and commands (no window needed).
evp_add_test(gui_model_test
  SOURCES viewer_model_test.cc mission_commands_test.cc circle_flight.cc
  LINKS evp_gui)

if(TARGET evp_gui_window)
  # Drawing without a window: plots into images, the scene rendered off-screen.
  evp_add_test(gui_render_test SOURCES render_test.cc circle_flight.cc LINKS evp_gui_window)
endif()

if(TARGET evp-viewer)
  # The program over multicast in a private network namespace, off-screen and under Xvfb.
  evp_add_test(gui_viewer_test
    SOURCES viewer_app_test.cc circle_flight.cc flight_publisher.cc
    LINKS evp_gui_window evp_test_support
    TIMEOUT 180)
  add_dependencies(gui_viewer_test evp-viewer)
endif()
