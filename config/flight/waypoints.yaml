# A waypoint list, world ENU (x east, y north, z height above take-off), metres.
pattern: waypoints
altitude_m: 6
speed_m_s: 2
waypoints:
  - {position_m: [10, 0, 6], hold_s: 2}
  - {position_m: [10, 10, 8], speed_m_s: 1.5}
  - {position_m: [0, 10, 6], hold_s: 1}
