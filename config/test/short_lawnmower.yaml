# A short lawnmower for the system tests (tests/system): two 20 m rows 5 m apart at 10 m, over
# the simulated field of config/sim (the same camera, SLAM and flight settings as the real
# simulated mission, only shorter: about 45 m of path, under a minute in the air).
pattern: lawnmower
altitude_m: 10
speed_m_s: 2
field_length_m: 20
field_width_m: 5
row_spacing_m: 5
estimate_timeout_s: 1.0
