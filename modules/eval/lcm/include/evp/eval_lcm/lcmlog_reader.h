#pragma once
/// Trajectories from EVP's LCM logs (lcm-logger files, as evp-record writes them), for evp-eval.
///
/// TrajectoryInput.channel picks the stream (exact channel name, vehicle suffix included):
/// - "POSE" (default): pose_t, world_from_camera; only OK and RELOCALIZED poses; time = the
///   image's capture time (header.utime).
/// - "GROUND_TRUTH": body_state_t, the simulator's true camera pose (world_from_camera).
/// - "GROUND_TRUTH:body": body_state_t, the body pose (world_from_body).
/// - "TELEMETRY:gps": telemetry_t GPS positions in the world frame (gps_position_m, identity
///   rotation), samples with a 2D/3D fix only.
/// Undecodable events on the chosen channel are counted and reported in Trajectory::name; a
/// log that ends mid-event keeps every event before the damage.

#include <memory>

#include "evp/eval/trajectory.h"

namespace evp::eval_lcm {

/// The reader to register as "lcmlog" (ReaderRegistry::Add).
std::unique_ptr<eval::TrajectoryReader> MakeLcmLogReader();

}  // namespace evp::eval_lcm
