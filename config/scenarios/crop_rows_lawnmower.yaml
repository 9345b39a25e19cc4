# Lawnmower along crop rows: 4 rows of 36 m, 10 m apart, at 15 m, 3 m/s, over
# crop_rows_nir_seneca_IMG_0539.jpg (near-infrared false colour; rows turned to run east-west).
name: crop_rows_lawnmower
description: "lawnmower 4 x 36 m, 10 m spacing, at 15 m and 3 m/s along crop rows"
ground:
  image_path: "$EVP_SHARED_DATA/textures/crop_rows_nir_seneca_IMG_0539.jpg"
  metres_per_px: 0.02       # README: about 2 cm/px
  yaw_deg: 29.0             # the rows run at -29 deg in the stored image: turn them east-west
  # Stored pixel (2320, 1520), in the middle of the rows, lands on the origin.
  centre_x_m: -10.75
  centre_y_m: -2.07
  border: reflect
  procedural: {size_px: 4096, seed: 41, row_spacing_px: 38, row_contrast: 0.35}
render:
  camera: {width: 640, height: 380, fx: 420, fy: 420, cx: 319.5, cy: 189.5}
  noise_sigma: 2.0
  seed: 4
trajectory:
  type: lawnmower
  altitude_m: 15.0
  speed_m_s: 3.0
  accel_m_s2: 1.0
  hover_s: 2.0
  line: {start_x_m: -18.0, start_y_m: -15.0, heading_deg: 0.0, length_m: 36.0}
  lawnmower: {rows: 4, spacing_m: 10.0}
  wobble: {roll_pitch_deg: 1.0, yaw_deg: 0.5, altitude_m: 0.05, frequency_hz: 0.6}
  seed: 4
telemetry:
  rate_hz: 50
  range_noise_m: 0.03
  baro_noise_m: 0.1
  baro_drift_m_per_sqrt_s: 0.01
  attitude_noise_deg: 0.2
capture:
  fps: 30
  exposure_s: 0.002
  gain_variation: 0.05
  image_format: jpg
  jpeg_quality: 95
