#pragma once
/// Saved maps: a Map (keyframes with their features and poses, points with their observations)
/// as bytes or a file, so that a later flight over the same field can relocalise in it and fly
/// in the same world frame.
///
/// Format (version 1), little-endian: magic "EVPMAP\0\1", u32 version, u64 payload size, the
/// payload (MapFileInfo, keyframes, points), u64 FNV-1a of everything before it. A keyframe
/// keeps its keypoints (undistorted px, octave), descriptors, pyramid scales, intrinsics and
/// pose; a point its position, descriptor, viewing range, counters and observations.
/// Covisibility is recomputed on loading, and the spanning tree is rebuilt in keyframe order
/// (each keyframe's parent is its best covisible among the earlier ones, as at insertion).
/// Ids are reassigned densely in saved order. BoW vectors are not stored: they depend on the
/// vocabulary and are recomputed from the descriptors.

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "evp/slam/data/map.h"

namespace evp::slam {

/// A file or byte string that is not a valid saved map (the message names the defect).
class MapFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a saved map says about itself.
struct MapFileInfo {
  /// The frame the map is expressed in: 0 = world metric (ENU, z up, m), 1 = first camera,
  /// up to scale (the values of WorldFrame / pose_t.FRAME_*).
  int32_t world_frame = 1;
  /// Wall-clock time of saving, us since the epoch (0 = unknown).
  int64_t saved_utime_us = 0;
  /// Free text (what saved it, which flight).
  std::string description;
};

/// A loaded map and its description.
struct LoadedMap {
  std::unique_ptr<Map> map;
  MapFileInfo info;
};

/// The bytes of `map` (the caller holds map.mutex() if the map is shared).
std::string SerializeMap(const Map& map, const MapFileInfo& info);
/// Parses bytes written by SerializeMap into `map`, replacing what it held (cleared first; the
/// caller holds its mutex if it is shared). Throws MapFileError (truncated, wrong magic or
/// version, checksum mismatch, ids or indices that do not refer to what they should, non-finite
/// values) and then leaves `map` untouched: everything is checked before the map is changed.
MapFileInfo DeserializeMapInto(const std::string& bytes, Map* map);
/// DeserializeMap into a new Map whose covisibility threshold is `covisibility_min_shared`.
LoadedMap DeserializeMap(const std::string& bytes, int covisibility_min_shared = 15);

/// Writes SerializeMap(map, info) to `path` (via a temporary file renamed into place, so a
/// crash never leaves half a map). Throws MapFileError if it cannot be written.
void SaveMapFile(const Map& map, const MapFileInfo& info, const std::string& path);
/// Reads a map file; throws MapFileError naming the file and the defect.
LoadedMap LoadMapFile(const std::string& path, int covisibility_min_shared = 15);

/// Writes `bytes` (from SerializeMap) to `path` atomically (temporary file renamed into place).
/// Throws MapFileError if it cannot be written. Lets a caller serialise under its map lock and
/// write after releasing it.
void WriteMapFileBytes(const std::string& bytes, const std::string& path);
/// The raw bytes of the file at `path` (not checked); throws MapFileError if it cannot be read.
std::string ReadMapFileBytes(const std::string& path);

}  // namespace evp::slam
