evp_add_test(flight_test
  SOURCES model_test.cc controller_test.cc mission_test.cc failsafe_test.cc
  LINKS evp_flight)
