# The built-in simulated mission: a lawnmower over a 30 x 20 m crop field at 10 m.
pattern: lawnmower
altitude_m: 10
speed_m_s: 2
field_length_m: 30
field_width_m: 20
row_spacing_m: 5
estimate_timeout_s: 1.0
