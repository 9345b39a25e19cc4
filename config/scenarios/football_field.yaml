# Seed field test 2: open football field, flight area about 27 x 28 m, low texture (mown grass).
# A lawnmower of 4 rows of 28 m, 9 m apart, at 12 m over the pitch of
# football_pitch_grass_boruszyn_img_4955.jpg (pitch centre at the field origin).
name: football_field
description: "lawnmower 4 x 28 m, 9 m spacing (27 x 28 m) at 12 m over a grass football pitch"
ground:
  image_path: "$EVP_SHARED_DATA/textures/football_pitch_grass_boruszyn_img_4955.jpg"
  metres_per_px: 0.035      # README: 3-4 cm/px (a 4.3 m car is about 125 px)
  # The pitch centre is at stored pixel (3328, 2202) of the 4608 x 3456 image: place the image
  # centre so that pixel lands on the origin.
  centre_x_m: -35.9
  centre_y_m: 16.6
  border: reflect
  procedural: {size_px: 3072, seed: 21, row_spacing_px: 0, row_contrast: 0.0}
render:
  camera: {width: 640, height: 380, fx: 420, fy: 420, cx: 319.5, cy: 189.5}
  noise_sigma: 2.0
  seed: 2
trajectory:
  type: lawnmower
  altitude_m: 12.0
  speed_m_s: 2.0
  accel_m_s2: 0.8
  hover_s: 2.0
  line: {start_x_m: -14.0, start_y_m: -13.5, heading_deg: 0.0, length_m: 28.0}
  lawnmower: {rows: 4, spacing_m: 9.0}
  wobble: {roll_pitch_deg: 1.0, yaw_deg: 0.5, altitude_m: 0.05, frequency_hz: 0.6}
  seed: 2
telemetry:
  rate_hz: 50
  range_noise_m: 0.03
  baro_noise_m: 0.1
  baro_drift_m_per_sqrt_s: 0.01
  attitude_noise_deg: 0.2
capture:
  fps: 30
  exposure_s: 0.002
  gain_variation: 0.08
  gain_period_s: 25
  image_format: jpg
  jpeg_quality: 95
