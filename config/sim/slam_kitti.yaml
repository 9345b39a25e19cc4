# SLAM options for KITTI odometry sequences (forward-looking car camera, 1226 x 370 grey images):
#   evp-slam-run --dataset ../shared/data/kitti07 --config config/sim/slam_kitti.yaml ...
# The camera comes from the sequence's calib.txt. As tests/slam/kitti_test.cc.
orb: {num_features: 2000, scale_factor: 1.2, num_levels: 8}
init:
  two_view:
    # The downward-camera rule (plane normal near the optical axis) is wrong for a forward
    # camera over a road: it picks the wrong homography solution (vertical motion).
    max_plane_tilt_deg: 0
mapping:
  # Free every keyframe in the BA while the map has <= 20 (module/local_mapper.h has the runs).
  ba_all_free_max_keyframes: 20
