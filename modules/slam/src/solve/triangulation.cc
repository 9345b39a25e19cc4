#include "evp/slam/solve/triangulation.h"

#include <Eigen/SVD>

#include <cmath>

namespace evp::slam {

std::optional<Eigen::Vector3d> TriangulateLinear(const Eigen::Matrix<double, 3, 4>& p1,
                                                 const Eigen::Matrix<double, 3, 4>& p2,
                                                 const Eigen::Vector2d& x1,
                                                 const Eigen::Vector2d& x2) {
  Eigen::Matrix4d a;
  a.row(0) = x1.x() * p1.row(2) - p1.row(0);
  a.row(1) = x1.y() * p1.row(2) - p1.row(1);
  a.row(2) = x2.x() * p2.row(2) - p2.row(0);
  a.row(3) = x2.y() * p2.row(2) - p2.row(1);
  if (!a.allFinite()) return std::nullopt;
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d x = svd.matrixV().col(3);
  if (!(std::abs(x(3)) > 1e-12 * x.head<3>().norm())) return std::nullopt;
  const Eigen::Vector3d p = x.head<3>() / x(3);
  if (!p.allFinite()) return std::nullopt;
  return p;
}

std::optional<TriangulatedPoint> TriangulateChecked(const TriangulationOptions& options,
                                                    const TriangulationView& view1,
                                                    const TriangulationView& view2) {
  const auto finite_view = [](const TriangulationView& v) {
    return v.pixel.allFinite() && v.cam_from_world.matrix().allFinite() && v.intrinsics.fx > 0 &&
           v.intrinsics.fy > 0 && std::isfinite(v.intrinsics.cx) &&
           std::isfinite(v.intrinsics.cy) && v.sigma_px > 0 && std::isfinite(v.sigma_px);
  };
  if (!finite_view(view1) || !finite_view(view2)) return std::nullopt;

  const Eigen::Vector3d xn1 = view1.intrinsics.Unproject(view1.pixel);
  const Eigen::Vector3d xn2 = view2.intrinsics.Unproject(view2.pixel);
  // Rays in the world frame.
  const Eigen::Vector3d ray1 = view1.cam_from_world.linear().transpose() * xn1;
  const Eigen::Vector3d ray2 = view2.cam_from_world.linear().transpose() * xn2;
  const double cos_rays = ray1.dot(ray2) / (ray1.norm() * ray2.norm());
  if (!(cos_rays < options.max_cos_parallax)) return std::nullopt;

  const Eigen::Matrix<double, 3, 4> p1 = view1.cam_from_world.matrix().topRows<3>();
  const Eigen::Matrix<double, 3, 4> p2 = view2.cam_from_world.matrix().topRows<3>();
  const auto x = TriangulateLinear(p1, p2, xn1.head<2>(), xn2.head<2>());
  if (!x) return std::nullopt;

  const Eigen::Vector3d c1 = view1.cam_from_world * *x;
  const Eigen::Vector3d c2 = view2.cam_from_world * *x;
  if (!(c1.z() > 0) || !(c2.z() > 0)) return std::nullopt;
  const double chi1 = (view1.intrinsics.Project(c1) - view1.pixel).squaredNorm() /
                      (view1.sigma_px * view1.sigma_px);
  const double chi2 = (view2.intrinsics.Project(c2) - view2.pixel).squaredNorm() /
                      (view2.sigma_px * view2.sigma_px);
  if (!(chi1 <= options.reprojection_chi2) || !(chi2 <= options.reprojection_chi2)) {
    return std::nullopt;
  }
  // Parallax at the point (equal to the ray angle up to numerical error).
  const Eigen::Vector3d o1 = view1.cam_from_world.inverse().translation();
  const Eigen::Vector3d o2 = view2.cam_from_world.inverse().translation();
  const Eigen::Vector3d n1 = *x - o1, n2 = *x - o2;
  TriangulatedPoint out;
  out.point_in_world = *x;
  out.cos_parallax = n1.dot(n2) / (n1.norm() * n2.norm());
  return out;
}

}  // namespace evp::slam
