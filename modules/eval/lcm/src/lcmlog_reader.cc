#include "evp/eval_lcm/lcmlog_reader.h"

#include <lcm/lcm-cpp.hpp>

#include <fstream>

#include "evp/body_state_t.hpp"
#include "evp/pose_t.hpp"
#include "evp/telemetry_t.hpp"

namespace evp::eval_lcm {
namespace {

Eigen::Isometry3d PoseFrom(const double* p, const double* q_wxyz) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3]).normalized()
                     .toRotationMatrix();
  out.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return out;
}

template <class T>
bool Decode(const lcm::LogEvent* ev, T* msg) {
  try {
    return msg->decode(ev->data, 0, ev->datalen) == ev->datalen;
  } catch (...) {
    return false;
  }
}

class LcmLogReader : public eval::TrajectoryReader {
 public:
  eval::Trajectory Read(const eval::TrajectoryInput& input) const override {
    {
      std::ifstream probe(input.path);
      if (!probe) throw eval::EvalError(input.path + ": cannot open the log");
    }
    lcm::LogFile log(input.path, "r");
    if (!log.good()) throw eval::EvalError(input.path + ": not an LCM log");
    std::string channel = input.channel.empty() ? "POSE" : input.channel;
    std::string variant;
    if (const auto colon = channel.find(':'); colon != std::string::npos) {
      variant = channel.substr(colon + 1);
      channel = channel.substr(0, colon);
    }
    eval::Trajectory traj;
    int64_t bad = 0, events = 0;
    double last_t = -1e300;
    while (const lcm::LogEvent* ev = log.readNextEvent()) {
      if (ev->channel != channel) continue;
      ++events;
      eval::StampedPose sp;
      bool ok = false;
      if (channel.rfind("POSE", 0) == 0) {
        evp::pose_t m;
        if (!Decode(ev, &m)) {
          ++bad;
          continue;
        }
        if (m.tracking_state != evp::pose_t::STATE_OK &&
            m.tracking_state != evp::pose_t::STATE_RELOCALIZED) {
          continue;
        }
        sp.t_s = m.header.utime * 1e-6;
        sp.world_from_camera = PoseFrom(m.position_m, m.orientation_wxyz);
        ok = true;
      } else if (channel.rfind("GROUND_TRUTH", 0) == 0) {
        evp::body_state_t m;
        if (!Decode(ev, &m)) {
          ++bad;
          continue;
        }
        sp.t_s = m.header.utime * 1e-6;
        sp.world_from_camera = variant == "body"
                                   ? PoseFrom(m.position_m, m.orientation_wxyz)
                                   : PoseFrom(m.camera_position_m, m.camera_orientation_wxyz);
        ok = true;
      } else if (channel.rfind("TELEMETRY", 0) == 0 && variant == "gps") {
        evp::telemetry_t m;
        if (!Decode(ev, &m)) {
          ++bad;
          continue;
        }
        if (m.gps_fix != evp::telemetry_t::GPS_2D && m.gps_fix != evp::telemetry_t::GPS_3D) continue;
        sp.t_s = m.header.utime * 1e-6;
        sp.world_from_camera.translation() =
            Eigen::Vector3d(m.gps_position_m[0], m.gps_position_m[1], m.gps_position_m[2]);
        ok = true;
      } else {
        throw eval::EvalError(input.path + ": channel '" + input.channel +
                              "' is not POSE, GROUND_TRUTH[:body] or TELEMETRY:gps");
      }
      if (!ok || !sp.world_from_camera.matrix().allFinite()) {
        ++bad;
        continue;
      }
      if (sp.t_s <= last_t) continue;  // keep strictly increasing times (duplicates dropped)
      last_t = sp.t_s;
      traj.poses.push_back(sp);
    }
    traj.name = input.path + " [" + input.channel + "]";
    if (bad > 0) traj.name += " (" + std::to_string(bad) + " undecodable events skipped)";
    if (events == 0) {
      throw eval::EvalError(input.path + ": no events on channel '" + channel + "'");
    }
    return traj;
  }

  std::string Describe() const override {
    return "lcmlog: an LCM log; --*-channel POSE | GROUND_TRUTH[:body] | TELEMETRY:gps";
  }
};

}  // namespace

std::unique_ptr<eval::TrajectoryReader> MakeLcmLogReader() {
  return std::make_unique<LcmLogReader>();
}

}  // namespace evp::eval_lcm
