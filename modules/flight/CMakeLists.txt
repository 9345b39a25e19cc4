# evp_flight: quadcopter model, sensors, navigation filter, controller, missions and the mission
# state machine. Pure: no LCM, no threads, no files.
evp_add_library(evp_flight
  SOURCES src/quad_model.cc src/wind.cc src/sensors.cc src/trajectory.cc src/controller.cc
          src/nav_filter.cc src/mission.cc src/flight_sim.cc
  LINKS evp_common Eigen3::Eigen)
