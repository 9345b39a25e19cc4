# SLAM settings for the simulated camera (intrinsics as in config/sim/gt_camera.yaml).
camera: {width: 640, height: 380, fx: 420, fy: 420, cx: 319.5, cy: 189.5, fps: 30}
orb: {num_features: 1000}
