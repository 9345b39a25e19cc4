# Seed field test 1: indoor circle of radius 2.2 m over a wooden floor, low altitude.
# Render: evp-render-flight --scenario config/scenarios/indoor_circle.yaml --out /tmp/indoor_circle
name: indoor_circle
description: "indoor circle r = 2.2 m at 1.8 m over a wood-plank floor (tiled 2 x 2 m texture)"
ground:
  image_path: "$EVP_SHARED_DATA/textures/floor_wood_planks_ambientcg_WoodFloor039_2K.jpg"
  metres_per_px: 0.001      # README: about 1 mm/px (16 planks of about 12 cm across the tile)
  centre_x_m: 0.0
  centre_y_m: 0.0
  border: wrap              # the tile repeats seamlessly: a floor larger than one tile
  procedural: {size_px: 2048, seed: 11, row_spacing_px: 0}   # without the shared data
render:
  camera: {width: 640, height: 380, fx: 420, fy: 420, cx: 319.5, cy: 189.5}
  noise_sigma: 2.0
  vignetting: 0.15          # indoor lighting falls off towards the corners
  seed: 1
trajectory:
  type: circle
  altitude_m: 1.8
  speed_m_s: 0.5
  accel_m_s2: 0.4
  hover_s: 2.0
  circle: {centre_x_m: 0.0, centre_y_m: 0.0, radius_m: 2.2, laps: 1.0}
  wobble: {roll_pitch_deg: 0.8, yaw_deg: 0.5, altitude_m: 0.02, frequency_hz: 0.7}
  seed: 1
telemetry:
  rate_hz: 50
  range_noise_m: 0.01
  baro_noise_m: 0.15        # a barometer is poor indoors
  baro_drift_m_per_sqrt_s: 0.02
  attitude_noise_deg: 0.2
capture:
  fps: 30
  exposure_s: 0.008         # indoor: longer exposure, visible blur
  gain_variation: 0.05
  image_format: png
