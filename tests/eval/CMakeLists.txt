evp_add_test(eval_test
  SOURCES trajectory_test.cc associate_test.cc align_test.cc metrics_test.cc cli_test.cc
  LINKS evp_eval)
