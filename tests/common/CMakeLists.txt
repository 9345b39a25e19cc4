evp_add_test(common_test SOURCES options_test.cc command_line_test.cc bounded_queue_test.cc stats_test.cc LINKS evp_common)
