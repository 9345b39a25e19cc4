#include "evp/render/flight_path.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "evp/common/options.h"

namespace evp::render {

namespace {

constexpr double kGravity = 9.81;    // m/s^2
constexpr double kPathStepM = 0.01;  // spacing of the planned path polyline, m

double Rad(double deg) { return deg * M_PI / 180.0; }

std::vector<Eigen::Vector2d> PlanPath(const FlightPathOptions& o) {
  std::vector<Eigen::Vector2d> p;
  auto segment = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const int n = std::max(1, int(std::ceil((b - a).norm() / kPathStepM)));
    for (int i = p.empty() ? 0 : 1; i <= n; ++i) p.push_back(a + (b - a) * (double(i) / n));
  };
  if (o.type == "circle") {
    const CircleOptions& c = o.circle;
    const double total = 2.0 * M_PI * c.laps;
    const int n = std::max(8, int(std::ceil(total * c.radius_m / kPathStepM)));
    for (int i = 0; i <= n; ++i) {
      const double a = Rad(c.start_deg) + total * i / n;
      p.emplace_back(c.centre_x_m + c.radius_m * std::cos(a),
                     c.centre_y_m + c.radius_m * std::sin(a));
    }
    return p;
  }
  const Eigen::Vector2d start(o.line.start_x_m, o.line.start_y_m);
  const Eigen::Vector2d d(std::cos(Rad(o.line.heading_deg)), std::sin(Rad(o.line.heading_deg)));
  const Eigen::Vector2d left(-d.y(), d.x());
  if (o.type == "line") {
    segment(start, start + o.line.length_m * d);
    return p;
  }
  const double s = o.lawnmower.spacing_m, len = o.line.length_m;
  for (int k = 0; k < o.lawnmower.rows; ++k) {
    const Eigen::Vector2d base = start + k * s * left;
    const bool forward = k % 2 == 0;
    const Eigen::Vector2d a = forward ? base : base + len * d;
    const Eigen::Vector2d b = forward ? base + len * d : base;
    segment(a, b);
    if (k + 1 == o.lawnmower.rows) break;
    // Half circle to the next row, turning left (forward rows) or right (backward rows).
    const Eigen::Vector2d centre = b + 0.5 * s * left;
    const int n = std::max(8, int(std::ceil(M_PI * 0.5 * s / kPathStepM)));
    for (int i = 1; i <= n; ++i) {
      const double phi = -M_PI / 2 + M_PI * i / n;
      const double along = forward ? std::cos(phi) : -std::cos(phi);
      p.push_back(centre + 0.5 * s * (along * d + std::sin(phi) * left));
    }
  }
  return p;
}

// Distance along the path at time tau after the start of motion: accelerate, cruise, brake.
double DistanceAt(double tau, double length, double v, double a) {
  double t_acc = v / a;
  double d_acc = 0.5 * a * t_acc * t_acc;
  if (2.0 * d_acc > length) {
    v = std::sqrt(a * length);
    t_acc = v / a;
    d_acc = 0.5 * length;
  }
  const double t_cruise = (length - 2.0 * d_acc) / v;
  if (tau <= 0.0) return 0.0;
  if (tau < t_acc) return 0.5 * a * tau * tau;
  if (tau < t_acc + t_cruise) return d_acc + v * (tau - t_acc);
  const double tb = tau - t_acc - t_cruise;
  if (tb < t_acc) return d_acc + v * t_cruise + v * tb - 0.5 * a * tb * tb;
  return length;
}

double MotionTime(double length, double v, double a) {
  const double t_acc = v / a, d_acc = 0.5 * v * t_acc;
  if (2.0 * d_acc > length) return 2.0 * std::sqrt(length / a);
  return 2.0 * t_acc + (length - 2.0 * d_acc) / v;
}

std::vector<double> Smooth(const std::vector<double>& x, double sigma_samples) {
  if (sigma_samples < 0.5) return x;
  const int r = int(std::ceil(3.0 * sigma_samples));
  std::vector<double> w(2 * r + 1);
  double sum = 0.0;
  for (int k = -r; k <= r; ++k)
    sum += w[k + r] = std::exp(-0.5 * k * k / (sigma_samples * sigma_samples));
  const int n = int(x.size());
  std::vector<double> out(x.size());
  for (int i = 0; i < n; ++i) {
    double acc = 0.0;
    for (int k = -r; k <= r; ++k) acc += w[k + r] * x[std::clamp(i + k, 0, n - 1)];
    out[i] = acc / sum;
  }
  return out;
}

// Sum of three sinusoids with RMS `rms`.
struct Wobble {
  double amp[3], freq[3], phase[3];
  Wobble(std::mt19937_64& rng, double rms, double base_hz) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double ratios[3] = {1.0, 1.7, 2.9};
    for (int k = 0; k < 3; ++k) {
      amp[k] = rms / std::sqrt(1.5);
      freq[k] = base_hz * ratios[k] * (0.85 + 0.3 * u(rng));
      phase[k] = 2.0 * M_PI * u(rng);
    }
  }
  double operator()(double t) const {
    double s = 0.0;
    for (int k = 0; k < 3; ++k) s += amp[k] * std::sin(2.0 * M_PI * freq[k] * t + phase[k]);
    return s;
  }
};

}  // namespace

Eigen::Isometry3d DownwardBodyFromCamera() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = Eigen::Vector3d(0, -1, 0);
  t.linear().col(1) = Eigen::Vector3d(-1, 0, 0);
  t.linear().col(2) = Eigen::Vector3d(0, 0, -1);
  return t;
}

void FlightPathOptions::Check() const {
  EVP_CONFIG_CHECK(type == "circle" || type == "line" || type == "lawnmower",
                   "trajectory.type must be circle, line or lawnmower, not '" + type + "'");
  EVP_CONFIG_CHECK(altitude_m > 0.1 && altitude_m < 1000.0,
                   "trajectory.altitude_m must be in (0.1, 1000)");
  EVP_CONFIG_CHECK(speed_m_s > 0.0 && speed_m_s < 50.0, "trajectory.speed_m_s must be in (0, 50)");
  EVP_CONFIG_CHECK(accel_m_s2 > 0.0 && accel_m_s2 < 20.0,
                   "trajectory.accel_m_s2 must be in (0, 20)");
  EVP_CONFIG_CHECK(hover_s >= 0.0 && hover_s < 600.0, "trajectory.hover_s must be in [0, 600)");
  EVP_CONFIG_CHECK(yaw_mode == "tangent" || yaw_mode == "fixed",
                   "trajectory.yaw_mode must be tangent or fixed");
  EVP_CONFIG_CHECK(std::isfinite(yaw_deg), "trajectory.yaw_deg must be finite");
  EVP_CONFIG_CHECK(yaw_smoothing_s >= 0.0 && path_smoothing_s >= 0.0,
                   "trajectory smoothing times must be >= 0");
  EVP_CONFIG_CHECK(circle.radius_m > 0.0 && circle.laps > 0.0 && circle.laps <= 100.0,
                   "trajectory.circle: radius_m must be > 0 and laps in (0, 100]");
  EVP_CONFIG_CHECK(line.length_m > 0.0 && line.length_m < 100000.0,
                   "trajectory.line.length_m must be > 0");
  EVP_CONFIG_CHECK(lawnmower.rows >= 1 && lawnmower.rows <= 1000 && lawnmower.spacing_m > 0.0,
                   "trajectory.lawnmower: rows must be >= 1 and spacing_m > 0");
  EVP_CONFIG_CHECK(wobble.roll_pitch_deg >= 0.0 && wobble.roll_pitch_deg < 30.0 &&
                       wobble.yaw_deg >= 0.0 && wobble.yaw_deg < 30.0 && wobble.altitude_m >= 0.0 &&
                       wobble.altitude_m < 0.5 * altitude_m && wobble.frequency_hz > 0.0 &&
                       wobble.frequency_hz < 20.0,
                   "trajectory.wobble out of range (angles < 30 deg, altitude < half the "
                   "altitude, 0 < frequency < 20 Hz)");
}

FlightPath::FlightPath(const FlightPathOptions& o) {
  o.Check();
  const std::vector<Eigen::Vector2d> path = PlanPath(o);
  std::vector<double> along(path.size(), 0.0);
  for (std::size_t i = 1; i < path.size(); ++i)
    along[i] = along[i - 1] + (path[i] - path[i - 1]).norm();
  length_m_ = along.back();
  const double t_motion = MotionTime(length_m_, o.speed_m_s, o.accel_m_s2);
  duration_s_ = t_motion + 2.0 * o.hover_s;
  const int n = int(std::ceil(duration_s_ / dt_s_)) + 1;

  std::vector<double> x(n), y(n), yaw(n);
  std::size_t seg = 0;
  double prev_yaw = 0.0;
  for (int i = 0; i < n; ++i) {
    const double s = DistanceAt(i * dt_s_ - o.hover_s, length_m_, o.speed_m_s, o.accel_m_s2);
    while (seg + 2 < along.size() && along[seg + 1] < s) ++seg;
    const double f =
        std::clamp((s - along[seg]) / std::max(1e-12, along[seg + 1] - along[seg]), 0.0, 1.0);
    const Eigen::Vector2d p = path[seg] + f * (path[seg + 1] - path[seg]);
    const Eigen::Vector2d tangent = path[seg + 1] - path[seg];
    x[i] = p.x();
    y[i] = p.y();
    double h = o.yaw_mode == "fixed" ? Rad(o.yaw_deg) : std::atan2(tangent.y(), tangent.x());
    if (i > 0) h = prev_yaw + std::remainder(h - prev_yaw, 2.0 * M_PI);  // unwrap
    yaw[i] = prev_yaw = h;
  }
  x = Smooth(x, o.path_smoothing_s / dt_s_);
  y = Smooth(y, o.path_smoothing_s / dt_s_);
  yaw = Smooth(yaw, o.yaw_smoothing_s / dt_s_);

  std::mt19937_64 rng(o.seed);
  const Wobble roll_w(rng, Rad(o.wobble.roll_pitch_deg), o.wobble.frequency_hz);
  const Wobble pitch_w(rng, Rad(o.wobble.roll_pitch_deg), o.wobble.frequency_hz);
  const Wobble yaw_w(rng, Rad(o.wobble.yaw_deg), o.wobble.frequency_hz);
  const Wobble alt_w(rng, o.wobble.altitude_m, 0.5 * o.wobble.frequency_hz);

  position_.resize(n);
  velocity_.resize(n);
  rpy_.resize(n);
  for (int i = 0; i < n; ++i)
    position_[i] = Eigen::Vector3d(x[i], y[i], o.altitude_m + alt_w(i * dt_s_));
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
    velocity_[i] = (position_[b] - position_[a]) / ((b - a) * dt_s_);
  }
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
    const Eigen::Vector3d acc = (velocity_[b] - velocity_[a]) / ((b - a) * dt_s_);
    // Thrust along body z balances gravity plus the acceleration (in the yawed frame).
    const double c = std::cos(yaw[i]), s = std::sin(yaw[i]);
    const double ax = c * acc.x() + s * acc.y(), ay = -s * acc.x() + c * acc.y();
    const double az = kGravity + acc.z();
    const double pitch = std::atan2(ax, az);
    const double roll = std::atan2(-ay, std::hypot(ax, az));
    const double t = i * dt_s_;
    rpy_[i] = Eigen::Vector3d(roll + roll_w(t), pitch + pitch_w(t), yaw[i] + yaw_w(t));
  }
}

BodyState FlightPath::At(double t_s) const {
  const double t = std::clamp(t_s, 0.0, duration_s_);
  const double fi = t / dt_s_;
  const std::size_t i = std::min(position_.size() - 2, std::size_t(fi));
  const double f = std::clamp(fi - double(i), 0.0, 1.0);
  BodyState s;
  s.t_s = t_s;
  const Eigen::Vector3d p = (1 - f) * position_[i] + f * position_[i + 1];
  const Eigen::Vector3d rpy = (1 - f) * rpy_[i] + f * rpy_[i + 1];
  s.velocity_m_s = (1 - f) * velocity_[i] + f * velocity_[i + 1];
  s.roll_rad = rpy.x();
  s.pitch_rad = rpy.y();
  s.yaw_rad = rpy.z();
  s.world_from_body.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  s.world_from_body.translation() = p;
  return s;
}

}  // namespace evp::render
