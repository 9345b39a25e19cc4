# evp_flight: quadcopter model, sensors, navigation filter, controller, missions and the mission
# state machine. Pure: no LCM, no threads, no files.
evp_add_library(evp_flight
  SOURCES src/quad_model.cc src/wind.cc src/sensors.cc src/trajectory.cc src/controller.cc
          src/nav_filter.cc src/mission.cc src/flight_sim.cc src/mavlink.cc src/mavlink_convert.cc
  LINKS evp_common Eigen3::Eigen)

# evp_flight_node: the simulated drone on the bus (TELEMETRY, GROUND_TRUTH, MISSION_CMD, POSE),
# and the base-station command client.
evp_add_library(evp_flight_node
  SOURCES node/msg_convert.cc node/flight_node.cc node/mission_client.cc node/mavlink_bridge.cc
  LINKS evp_flight evp_transport)

evp_add_app(evp-flight SOURCES apps/evp_flight_main.cc LINKS evp_flight_node)
evp_add_app(evp-mission SOURCES apps/evp_mission_main.cc LINKS evp_flight_node)
evp_add_app(evp-mavlink SOURCES apps/evp_mavlink_main.cc LINKS evp_flight_node)
