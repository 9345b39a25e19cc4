evp_add_test(record_test SOURCES log2db_test.cc LINKS evp_record ${OpenCV_LIBS})
add_dependencies(record_test evp-log2db)
evp_add_test(record_netns_test SOURCES record_netns_test.cc
  LINKS evp_record evp_test_support ${OpenCV_LIBS} LABELS netns)
add_dependencies(record_netns_test evp-record)
