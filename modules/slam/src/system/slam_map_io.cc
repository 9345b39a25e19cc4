// Slam::SaveMap / Slam::LoadMap: saved maps (data/map_file.h) wired into the facade.
#include <chrono>
#include <cmath>

#include "evp/common/log.h"
#include "evp/slam/system/slam.h"

namespace evp::slam {
namespace {

// Intrinsics of a saved keyframe and of this system's camera must agree to this (px): they come
// from the same camera file, so anything above rounding means another camera or calibration.
constexpr double kIntrinsicsTolerancePx = 1e-3;

bool SameIntrinsics(const PinholeIntrinsics& a, const PinholeIntrinsics& b) {
  return std::abs(a.fx - b.fx) <= kIntrinsicsTolerancePx &&
         std::abs(a.fy - b.fy) <= kIntrinsicsTolerancePx &&
         std::abs(a.cx - b.cx) <= kIntrinsicsTolerancePx &&
         std::abs(a.cy - b.cy) <= kIntrinsicsTolerancePx;
}

std::string Describe(const PinholeIntrinsics& k) {
  return "fx " + std::to_string(k.fx) + " fy " + std::to_string(k.fy) + " cx " +
         std::to_string(k.cx) + " cy " + std::to_string(k.cy);
}

}  // namespace

void Slam::SaveMap(const std::string& path, const std::string& description) {
  MapFileInfo info;
  info.description = description;
  info.saved_utime_us = std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
  std::string bytes;
  int keyframes = 0, points = 0;
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    keyframes = map_->NumKeyFrames();
    points = map_->NumPoints();
    if (keyframes == 0) {
      counters_.Add("map.save_failed");
      throw MapFileError("cannot save '" + path + "': there is no map yet (no keyframe)");
    }
    info.world_frame = static_cast<int32_t>(world_frame());
    bytes = SerializeMap(*map_, info);
  }
  try {
    WriteMapFileBytes(bytes, path);
  } catch (const MapFileError&) {
    counters_.Add("map.save_failed");
    throw;
  }
  counters_.Add("map.saved");
  spdlog::info("saved map '{}': {} keyframes, {} points, {}, {} bytes", path, keyframes, points,
               info.world_frame == 0 ? "world metric" : "first camera up to scale", bytes.size());
}

MapFileInfo Slam::LoadMap(const std::string& path) {
  std::lock_guard<std::mutex> api(track_mutex_);
  // Read and check everything before anything changes: a bad file leaves the running map.
  std::string bytes;
  LoadedMap checked;
  try {
    bytes = ReadMapFileBytes(path);
    try {
      checked = DeserializeMap(bytes, options_.covisibility_min_shared);
    } catch (const MapFileError& e) {
      throw MapFileError(path + ": " + e.what());
    }
    if (checked.map->NumKeyFrames() == 0) {
      throw MapFileError(path + ": the map has no keyframes");
    }
    for (const auto& [id, kf] : checked.map->keyframes()) {
      if (!SameIntrinsics(kf->features->intrinsics(), camera_->intrinsics())) {
        throw MapFileError(path + ": keyframe " + std::to_string(id.value) + " was made with " +
                           Describe(kf->features->intrinsics()) + ", this camera has " +
                           Describe(camera_->intrinsics()));
      }
    }
  } catch (const MapFileError&) {
    counters_.Add("map.load_failed");
    throw;
  }
  checked.map.reset();

  // The mapping and loop threads finish (abandoning a running BA) before the map is replaced.
  StopMapper();
  MapFileInfo info;
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    // Checked above: the same bytes parse again into the map every thread refers to.
    info = DeserializeMapInto(bytes, map_.get());
    records_.clear();
    pending_.clear();
    pending_corrections_.clear();
    database_.Clear();
    for (KeyFrameId id : map_->KeyFrameIds()) AddToDatabaseLocked(id);
    if (loop_closer_) loop_closer_->Reset();
    ++map_epoch_;
    initializer_->Reset();
    mapper_->Reset();
    aligner_->MarkLoaded(info.world_frame == static_cast<int32_t>(WorldFrame::kWorldMetric));
    metric_ = aligner_->aligned();
    // A new tracker has no last frame, reference keyframe nor velocity: its first Track()
    // goes straight to relocalisation (local candidates: the most recent keyframes; then the
    // keyframe database over the whole map).
    tracker_ = std::make_unique<Tracker>(options_.tracking, options_.matcher, map_.get());
    ConnectTracker();
    initialized_ = true;
    lost_frames_ = 0;
    map_loaded_ = true;
    last_state_ = TrackingState::kLost;
    last_world_from_camera_.reset();
    ++reset_counter_;
    counters_.Add("map.loaded");
    if (!vocabulary_) {
      spdlog::warn("map '{}' loaded without place recognition (place.enabled false): only the "
                   "most recent keyframes are tried for relocalisation", path);
    }
    spdlog::info("loaded map '{}': {} keyframes, {} points, {}, saved at {} us: '{}'", path,
                 map_->NumKeyFrames(), map_->NumPoints(),
                 metric_ ? "world metric" : "first camera up to scale", info.saved_utime_us,
                 info.description);
  }
  if (options_.threading == "async") StartMapper();
  return info;
}

}  // namespace evp::slam
