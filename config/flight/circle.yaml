# The seed system's indoor test: a circle of radius 2.2 m around the take-off point.
pattern: circle
altitude_m: 2.5
speed_m_s: 0.8
circle_radius_m: 2.2
circle_laps: 2
estimate_timeout_s: 1.0
