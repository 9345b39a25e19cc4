#include "evp/slam/loop/sim3_poses.h"

#include "evp/slam/module/tracker.h"

namespace evp::slam {

Sim3 ToSim3(const Eigen::Isometry3d& cam_from_world, double scale) {
  Sim3 s;
  s.scale = scale;
  s.rotation = cam_from_world.linear();
  s.translation = scale * cam_from_world.translation();
  return s;
}

Eigen::Isometry3d RigidOf(const Sim3& s) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = s.rotation;
  p.translation() = s.translation / s.scale;
  return Orthonormalized(p);
}

Eigen::Isometry3d MoveRigid(const Eigen::Isometry3d& cam_from_world, const Sim3& new_from_old) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = cam_from_world.linear() * new_from_old.rotation.transpose();
  out.translation() = -(out.linear() * (new_from_old * cam_from_world.inverse().translation()));
  return Orthonormalized(out);
}

}  // namespace evp::slam
