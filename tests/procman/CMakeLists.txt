evp_add_test(procman_test
  SOURCES config_test.cc exec_split_test.cc run_id_test.cc sheriff_core_test.cc
  LINKS evp_procman)
# Real child processes (SIGCHLD handler, forkpty): a binary of their own.
evp_add_test(procman_deputy_core_test SOURCES deputy_core_test.cc LINKS evp_procman TIMEOUT 120)
# The programs over LCM, each test in a private network namespace.
evp_add_test(procman_system_test SOURCES system_test.cc LINKS evp_test_support util TIMEOUT 180)
evp_add_test(procman_twohost_test SOURCES twohost_test.cc LINKS evp_test_support TIMEOUT 120)
add_dependencies(procman_system_test evp-deputy evp-sheriff)
add_dependencies(procman_twohost_test evp-deputy evp-sheriff)
