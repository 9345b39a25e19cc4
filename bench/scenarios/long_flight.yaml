# Scaling benchmark: a 10-minute survey (duration_s cuts the flight at 600 s) over the paved
# yard of the seed's textured-square test: a lawnmower of 60 m rows, 10 m apart, at 10 m and
# 2 m/s. Used by bench/run-all for tracking time and memory against flight length, the number
# of features, and the IMAGE -> POSE latency of evp-camera + evp-slam.
name: long_flight
description: "10-minute lawnmower, 60 m rows 10 m apart, at 10 m and 2 m/s over a paved yard"
ground:
  image_path: "$EVP_SHARED_DATA/textures/paved_yard_farm_boruszyn_img_4929.jpg"
  metres_per_px: 0.035
  centre_x_m: 42.1
  centre_y_m: 6.7
  border: reflect
  procedural: {size_px: 3072, seed: 51, row_spacing_px: 0}
render:
  camera: {width: 640, height: 380, fx: 420, fy: 420, cx: 319.5, cy: 189.5}
  noise_sigma: 2.0
  seed: 5
trajectory:
  type: lawnmower
  altitude_m: 10.0
  speed_m_s: 2.0
  accel_m_s2: 0.8
  hover_s: 2.0
  line: {start_x_m: -30.0, start_y_m: -90.0, heading_deg: 0.0, length_m: 60.0}
  lawnmower: {rows: 18, spacing_m: 10.0}
  wobble: {roll_pitch_deg: 1.0, yaw_deg: 0.5, altitude_m: 0.05, frequency_hz: 0.6}
  seed: 5
telemetry:
  rate_hz: 50
  range_noise_m: 0.03
  baro_noise_m: 0.1
  baro_drift_m_per_sqrt_s: 0.01
  attitude_noise_deg: 0.2
capture:
  fps: 30
  duration_s: 600
  exposure_s: 0.002
  gain_variation: 0.05
  image_format: jpg
  jpeg_quality: 90
