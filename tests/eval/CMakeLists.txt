evp_add_test(eval_test
  SOURCES trajectory_test.cc associate_test.cc align_test.cc metrics_test.cc cli_test.cc
  LINKS evp_eval)
evp_add_test(eval_lcmlog_test SOURCES lcmlog_reader_test.cc LINKS evp_eval_lcm)
