# evp_common: options/YAML, logging, time, stop token and shutdown, bounded queue, counters,
# channel names. Depends on nothing of the project.
evp_add_library(evp_common
  SOURCES src/options.cc src/command_line.cc src/stop_token.cc src/time.cc src/counters.cc src/log.cc
  LINKS yaml-cpp spdlog::spdlog Threads::Threads)
