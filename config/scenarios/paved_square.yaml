# Seed field test 3: paved square, flight area about 27.5 x 9 m, rich texture.
# Two 27.5 m passes 9 m apart (out and back) at 10 m over the concrete-slab yard of
# paved_yard_farm_boruszyn_img_4929.jpg, with barns, hay bales and tracks around it.
name: paved_square
description: "out-and-back 2 x 27.5 m, 9 m apart (27.5 x 9 m) at 10 m over a paved slab yard"
ground:
  image_path: "$EVP_SHARED_DATA/textures/paved_yard_farm_boruszyn_img_4929.jpg"
  metres_per_px: 0.035      # README: 3-4 cm/px
  # The slab yard's centre is at stored pixel (1101, 1920) of the 4608 x 3456 image.
  centre_x_m: 42.1
  centre_y_m: 6.7
  border: reflect
  procedural: {size_px: 3072, seed: 31, row_spacing_px: 0}
render:
  camera: {width: 640, height: 380, fx: 420, fy: 420, cx: 319.5, cy: 189.5}
  noise_sigma: 2.0
  seed: 3
trajectory:
  type: lawnmower
  altitude_m: 10.0
  speed_m_s: 1.5
  accel_m_s2: 0.8
  hover_s: 2.0
  line: {start_x_m: -13.75, start_y_m: -4.5, heading_deg: 0.0, length_m: 27.5}
  lawnmower: {rows: 2, spacing_m: 9.0}
  wobble: {roll_pitch_deg: 1.0, yaw_deg: 0.5, altitude_m: 0.05, frequency_hz: 0.6}
  seed: 3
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
