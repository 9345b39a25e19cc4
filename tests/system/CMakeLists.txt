# System tests: the real programs together, each test in network namespaces of its own
# (needs root; skipped otherwise). Every test flies the short mission of config/test.
set(EVP_SYSTEM_PROGRAMS evp-flight evp-mission evp-camera evp-slam evp-record evp-log2db evp-eval)
# Closed loop and failsafe: the programs started by the test, as a deployment starts them.
evp_add_test(system_closed_loop_test SOURCES closed_loop_test.cc
  LINKS evp_record evp_lcmtypes evp_test_support Eigen3::Eigen LABELS "netns;system" TIMEOUT 600)
add_dependencies(system_closed_loop_test ${EVP_SYSTEM_PROGRAMS})
# The same system started by procman (procman/evp.pmd on two hosts, procman/evp-local.pmd on one).
evp_add_test(system_procman_test SOURCES procman_test.cc
  LINKS evp_record evp_lcmtypes evp_test_support Eigen3::Eigen LABELS "netns;system" TIMEOUT 900)
add_dependencies(system_procman_test ${EVP_SYSTEM_PROGRAMS} evp-deputy evp-sheriff)
