# The simulated downward camera of the built-in flight: renders what the simulator's true camera
# pose (GROUND_TRUTH) sees of the ground. Procedural ground, so no image files are needed.
ground:
  metres_per_px: 0.02          # 3072 px -> 61 m square centred on the take-off point
  border: reflect
  procedural: {size_px: 3072, seed: 7}
render:
  camera: {width: 640, height: 380, fx: 420, fy: 420, cx: 319.5, cy: 189.5}
  noise_sigma: 1.5
  seed: 7
fps: 30
exposure_s: 0.004
