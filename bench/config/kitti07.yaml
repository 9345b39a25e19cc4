# evp-slam-run settings for KITTI-07 in the benchmarks (camera from the sequence's calib.txt):
# 2000 features, 8 levels, scale 1.2, as ORB-SLAM2's KITTI04-12.yaml and tests/slam/kitti_test.cc.
orb: {num_features: 2000, scale_factor: 1.2, num_levels: 8}
