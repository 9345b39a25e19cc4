# evp_eval_lcm: reading trajectories from EVP LCM logs (POSE, GROUND_TRUTH, GPS in TELEMETRY).
evp_add_library(evp_eval_lcm SOURCES src/lcmlog_reader.cc LINKS evp_eval evp_lcmtypes)
