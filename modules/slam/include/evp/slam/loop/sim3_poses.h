#pragma once
/// Rigid camera poses and similarities of a map moved by loop closing: conversions both ways and
/// a camera carried along with a similarity of its world.

#include <Eigen/Geometry>

#include "evp/slam/solve/sim3.h"

namespace evp::slam {

/// The rigid pose [R | t] seen at scale `scale` (x_cam = scale * (R x + t)) as a similarity.
Sim3 ToSim3(const Eigen::Isometry3d& cam_from_world, double scale = 1.0);

/// The rigid part of a similarity cam_from_world: its rotation, translation / scale.
Eigen::Isometry3d RigidOf(const Sim3& s);

/// A keyframe's rigid cam_from_world after the world moves by `new_from_old`: the centre moves
/// with the similarity, the orientation with its rotation (lengths scale, the camera does not).
Eigen::Isometry3d MoveRigid(const Eigen::Isometry3d& cam_from_world, const Sim3& new_from_old);

}  // namespace evp::slam
