# A lawnmower over a crop field: rows along x (east) from the take-off point, stepping north.
pattern: lawnmower
altitude_m: 10
speed_m_s: 3
field_length_m: 30
field_width_m: 20
row_spacing_m: 5
estimate_timeout_s: 1.0
