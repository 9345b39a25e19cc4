evp_add_test(flight_test
  SOURCES model_test.cc controller_test.cc mission_test.cc failsafe_test.cc
  LINKS evp_flight)
evp_add_test(flight_node_test SOURCES flight_node_test.cc LINKS evp_flight_node TIMEOUT 60)
evp_add_test(flight_apps_test SOURCES flight_apps_test.cc
  LINKS evp_common evp_test_support LABELS netns TIMEOUT 120)
add_dependencies(flight_apps_test evp-flight evp-mission)
# Needs node and `npm install` in tools/mavlink-check (node-mavlink).
evp_add_test(mavlink_test SOURCES mavlink_test.cc LINKS evp_flight_node TIMEOUT 60)
