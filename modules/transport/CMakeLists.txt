# evp_transport: typed, validated LCM publish/subscribe (Bus), the node status reporter.
evp_add_library(evp_transport
  SOURCES src/bus.cc src/validate.cc src/status_reporter.cc
  LINKS evp_common evp_lcmtypes)
