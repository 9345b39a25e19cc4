#include "evp/slam/data/map_file.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "evp/common/binary_io.h"

namespace evp::slam {
namespace {

constexpr char kMagic[8] = {'E', 'V', 'P', 'M', 'A', 'P', '\0', '\1'};
constexpr uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 8 + 4 + 8;  // magic, version, payload size
constexpr std::size_t kDescriptorBytes = 32;
/// Bounds on what a sane file holds (guards allocations against corrupt counts).
constexpr std::size_t kMaxDescriptionBytes = 1 << 16;
constexpr int kMaxLevels = 32;
/// Smallest encoded sizes, bytes (for ByteReader::Count).
constexpr std::size_t kKeypointBytes = 5 * 4 + 2 * 4 + kDescriptorBytes;
constexpr std::size_t kObservationBytes = 8 + 4;
constexpr std::size_t kKeyFrameMinBytes = 3 * 8 + 12 * 8 + 4 + 8 + 8 * 8 + 4;
constexpr std::size_t kPointMinBytes = 8 + 3 * 8 + 2 * 8 + 2 * 4 + kDescriptorBytes + 3 * 8 + 2 * 8 + 4;

void PutPose(ByteWriter* w, const Eigen::Isometry3d& pose) {
  const Eigen::Matrix<double, 3, 4> m = pose.matrix().topRows<3>();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) w->F64(m(r, c));
  }
}

void PutKeyFrame(ByteWriter* w, const KeyFrame& kf) {
  w->I64(kf.id.value);
  w->I64(kf.frame_id.value);
  w->I64(kf.utime_us);
  PutPose(w, kf.cam_from_world);
  const Features& f = *kf.features;
  w->I32(f.scales().num_levels);
  w->F64(f.scales().scale_factor);
  const PinholeIntrinsics& k = f.intrinsics();
  for (double v : {k.fx, k.fy, k.cx, k.cy}) w->F64(v);
  const ImageBounds& b = f.bounds();
  for (double v : {b.min_x, b.max_x, b.min_y, b.max_y}) w->F64(v);
  w->U32(static_cast<uint32_t>(f.size()));
  for (int i = 0; i < f.size(); ++i) {
    const cv::KeyPoint& kp = f.keypoint(i);
    for (float v : {kp.pt.x, kp.pt.y, kp.size, kp.angle, kp.response}) w->F32(v);
    w->I32(kp.octave);
    w->I32(kp.class_id);
    w->Bytes(f.descriptor(i), kDescriptorBytes);
  }
}

void PutPoint(ByteWriter* w, const MapPoint& mp) {
  w->I64(mp.id.value);
  for (int i = 0; i < 3; ++i) w->F64(mp.position_in_world[i]);
  w->I64(mp.first_keyframe.value);
  w->I64(mp.reference_keyframe.value);
  w->I32(mp.visible);
  w->I32(mp.found);
  if (mp.descriptor.total() == kDescriptorBytes && mp.descriptor.type() == CV_8U) {
    w->Bytes(mp.descriptor.ptr<uint8_t>(0), kDescriptorBytes);
  } else {
    const uint8_t zeros[kDescriptorBytes] = {};
    w->Bytes(zeros, kDescriptorBytes);
  }
  for (int i = 0; i < 3; ++i) w->F64(mp.normal[i]);
  w->F64(mp.min_distance);
  w->F64(mp.max_distance);
  w->U32(static_cast<uint32_t>(mp.observations.size()));
  for (const auto& [kf, index] : mp.observations) {
    w->I64(kf.value);
    w->I32(index);
  }
}

/// A keyframe as read, before it goes into the new Map.
struct KeyFrameRecord {
  int64_t id = -1;
  std::unique_ptr<KeyFrame> keyframe;
};

/// A point as read.
struct PointRecord {
  int64_t id = -1;
  MapPoint point;  // ids inside still the saved ones
  std::vector<std::pair<int64_t, int>> observations;
};

double Finite(ByteReader* r, const char* what) {
  const double v = r->F64();
  if (!std::isfinite(v)) r->Fail(std::string("non-finite ") + what);
  return v;
}

Eigen::Isometry3d GetPose(ByteReader* r) {
  Eigen::Matrix<double, 3, 4> m;
  for (int row = 0; row < 3; ++row) {
    for (int c = 0; c < 4; ++c) m(row, c) = Finite(r, "pose");
  }
  const Eigen::Matrix3d rot = m.leftCols<3>();
  if ((rot * rot.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || rot.determinant() < 0) {
    r->Fail("pose rotation is not a rotation");
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rot;
  pose.translation() = m.col(3);
  return pose;
}

KeyFrameRecord GetKeyFrame(ByteReader* r) {
  KeyFrameRecord rec;
  rec.id = r->I64();
  if (rec.id < 0) r->Fail("negative keyframe id");
  auto kf = std::make_unique<KeyFrame>();
  kf->frame_id = FrameId(r->I64());
  kf->utime_us = r->I64();
  kf->cam_from_world = GetPose(r);
  const int32_t levels = r->I32();
  const double scale_factor = Finite(r, "scale factor");
  if (levels < 1 || levels > kMaxLevels || scale_factor < 1.0 || scale_factor > 4.0) {
    r->Fail("pyramid of " + std::to_string(levels) + " levels, factor " + std::to_string(scale_factor));
  }
  PinholeIntrinsics k;
  k.fx = Finite(r, "fx");
  k.fy = Finite(r, "fy");
  k.cx = Finite(r, "cx");
  k.cy = Finite(r, "cy");
  if (k.fx <= 0 || k.fy <= 0) r->Fail("non-positive focal length");
  ImageBounds b;
  b.min_x = Finite(r, "bounds");
  b.max_x = Finite(r, "bounds");
  b.min_y = Finite(r, "bounds");
  b.max_y = Finite(r, "bounds");
  if (!(b.max_x > b.min_x && b.max_y > b.min_y)) r->Fail("empty image bounds");
  const uint32_t n = r->Count(kKeypointBytes);
  std::vector<cv::KeyPoint> keypoints(n);
  cv::Mat descriptors(static_cast<int>(n), static_cast<int>(kDescriptorBytes), CV_8U);
  for (uint32_t i = 0; i < n; ++i) {
    cv::KeyPoint& kp = keypoints[i];
    float v[5];
    for (float& x : v) {
      x = r->F32();
      if (!std::isfinite(x)) r->Fail("non-finite keypoint");
    }
    kp.pt = {v[0], v[1]};
    kp.size = v[2];
    kp.angle = v[3];
    kp.response = v[4];
    kp.octave = r->I32();
    kp.class_id = r->I32();
    if (kp.octave < 0 || kp.octave >= levels) r->Fail("keypoint octave " + std::to_string(kp.octave));
    r->Bytes(descriptors.ptr<uint8_t>(static_cast<int>(i)), kDescriptorBytes);
  }
  kf->features = std::make_shared<Features>(std::move(keypoints), descriptors,
                                            ScaleLevels::Make(levels, scale_factor), k, b);
  rec.keyframe = std::move(kf);
  return rec;
}

PointRecord GetPoint(ByteReader* r) {
  PointRecord rec;
  rec.id = r->I64();
  if (rec.id < 0) r->Fail("negative point id");
  MapPoint& mp = rec.point;
  for (int i = 0; i < 3; ++i) mp.position_in_world[i] = Finite(r, "point position");
  mp.first_keyframe = KeyFrameId(r->I64());
  mp.reference_keyframe = KeyFrameId(r->I64());
  mp.visible = r->I32();
  mp.found = r->I32();
  if (mp.visible < 0 || mp.found < 0) r->Fail("negative point counters");
  mp.descriptor = cv::Mat(1, static_cast<int>(kDescriptorBytes), CV_8U);
  r->Bytes(mp.descriptor.ptr<uint8_t>(0), kDescriptorBytes);
  for (int i = 0; i < 3; ++i) mp.normal[i] = Finite(r, "point normal");
  mp.min_distance = Finite(r, "point distance");
  mp.max_distance = Finite(r, "point distance");
  const uint32_t n = r->Count(kObservationBytes);
  if (n == 0) r->Fail("point " + std::to_string(rec.id) + " without observations");
  for (uint32_t i = 0; i < n; ++i) {
    const int64_t kf = r->I64();
    const int32_t index = r->I32();
    rec.observations.emplace_back(kf, index);
  }
  return rec;
}

}  // namespace

std::string SerializeMap(const Map& map, const MapFileInfo& info) {
  ByteWriter w;
  w.Bytes(kMagic, sizeof(kMagic));
  w.U32(kVersion);
  w.U64(0);  // payload size, filled in below
  const std::size_t payload_begin = w.bytes().size();
  w.I32(info.world_frame);
  w.I64(info.saved_utime_us);
  w.String(info.description);
  const std::vector<KeyFrameId> kf_ids = map.KeyFrameIds();
  w.U32(static_cast<uint32_t>(kf_ids.size()));
  for (KeyFrameId id : kf_ids) PutKeyFrame(&w, *map.keyframe(id));
  const std::vector<MapPointId> mp_ids = map.PointIds();
  w.U32(static_cast<uint32_t>(mp_ids.size()));
  for (MapPointId id : mp_ids) PutPoint(&w, *map.point(id));
  std::string& bytes = w.mutable_bytes();
  const uint64_t payload = bytes.size() - payload_begin;
  for (int i = 0; i < 8; ++i) bytes[12 + i] = static_cast<char>((payload >> (8 * i)) & 0xff);
  w.U64(Fnv1a64(bytes.data(), bytes.size()));
  return std::move(bytes);
}

MapFileInfo DeserializeMapInto(const std::string& bytes, Map* map_out) {
  auto fail = [](const std::string& why) -> void { throw MapFileError("bad map: " + why); };
  if (bytes.size() < kHeaderBytes + 8) fail("truncated (" + std::to_string(bytes.size()) + " bytes)");
  if (std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) fail("not an EVP map file (wrong magic)");
  ByteReader header(bytes, 8, kHeaderBytes);
  const uint32_t version = header.U32();
  if (version != kVersion) {
    fail("version " + std::to_string(version) + ", this build reads " + std::to_string(kVersion));
  }
  const uint64_t payload = header.U64();
  if (payload != bytes.size() - kHeaderBytes - 8) {
    fail(std::string(payload > bytes.size() - kHeaderBytes - 8 ? "truncated" : "trailing bytes") +
         ": " + std::to_string(bytes.size()) + " bytes, the header says " +
         std::to_string(payload + kHeaderBytes + 8));
  }
  ByteReader sum(bytes, bytes.size() - 8, bytes.size());
  if (sum.U64() != Fnv1a64(bytes.data(), bytes.size() - 8)) fail("checksum mismatch (corrupt file)");

  MapFileInfo info;
  std::vector<KeyFrameRecord> keyframes;
  std::vector<PointRecord> points;
  try {
    ByteReader r(bytes, kHeaderBytes, bytes.size() - 8);
    info.world_frame = r.I32();
    if (info.world_frame != 0 && info.world_frame != 1) r.Fail("unknown world frame");
    info.saved_utime_us = r.I64();
    info.description = r.String(kMaxDescriptionBytes);
    const uint32_t nk = r.Count(kKeyFrameMinBytes);
    for (uint32_t i = 0; i < nk; ++i) keyframes.push_back(GetKeyFrame(&r));
    const uint32_t np = r.Count(kPointMinBytes);
    for (uint32_t i = 0; i < np; ++i) points.push_back(GetPoint(&r));
    if (!r.done()) r.Fail(std::to_string(r.remaining()) + " unread payload bytes");
  } catch (const BinaryFormatError& e) {
    fail(e.what());
  }

  // Cross-references: every id refers to something saved, every keypoint observes one point.
  std::unordered_map<int64_t, std::size_t> kf_index;
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    if (!kf_index.emplace(keyframes[i].id, i).second) {
      fail("keyframe id " + std::to_string(keyframes[i].id) + " twice");
    }
  }
  if (!points.empty() && keyframes.empty()) fail("points without keyframes");
  std::set<std::pair<int64_t, int>> used_keypoints;
  std::set<int64_t> point_ids;
  for (const PointRecord& p : points) {
    const std::string name = "point " + std::to_string(p.id);
    if (!point_ids.insert(p.id).second) fail(name + " twice");
    std::set<int64_t> seen_by;
    for (const auto& [kf, index] : p.observations) {
      auto it = kf_index.find(kf);
      if (it == kf_index.end()) fail(name + " observed by unknown keyframe " + std::to_string(kf));
      if (index < 0 || index >= keyframes[it->second].keyframe->features->size()) {
        fail(name + ": keypoint index " + std::to_string(index) + " out of range");
      }
      if (!seen_by.insert(kf).second) fail(name + " observed twice by keyframe " + std::to_string(kf));
      if (!used_keypoints.emplace(kf, index).second) {
        fail("keyframe " + std::to_string(kf) + " keypoint " + std::to_string(index) +
             " observes two points");
      }
    }
    if (!seen_by.count(p.point.reference_keyframe.value)) fail(name + ": reference keyframe not an observer");
  }

  // Build the new map: keyframes in saved order, points, then per keyframe in order its
  // observations and connections (so each parent is an earlier keyframe, as at insertion).
  Map& map = *map_out;
  map.Clear();
  std::unordered_map<int64_t, KeyFrameId> new_kf;
  for (KeyFrameRecord& rec : keyframes) new_kf[rec.id] = map.AddKeyFrame(std::move(rec.keyframe));
  std::vector<std::vector<std::pair<int, MapPointId>>> observations_of(keyframes.size());
  for (PointRecord& p : points) {
    const MapPointId id = map.AddMapPoint(p.point.position_in_world, new_kf.at(p.point.reference_keyframe.value));
    MapPoint* mp = map.mutable_point(id);
    auto first = new_kf.find(p.point.first_keyframe.value);
    mp->first_keyframe = first != new_kf.end() ? first->second : mp->reference_keyframe;
    mp->visible = p.point.visible;
    mp->found = p.point.found;
    mp->descriptor = p.point.descriptor;
    mp->normal = p.point.normal;
    mp->min_distance = p.point.min_distance;
    mp->max_distance = p.point.max_distance;
    for (const auto& [kf, index] : p.observations) observations_of[kf_index.at(kf)].emplace_back(index, id);
  }
  const std::vector<KeyFrameId> ids = map.KeyFrameIds();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    for (const auto& [index, mp] : observations_of[i]) map.AddObservation(ids[i], index, mp);
    map.UpdateConnections(ids[i]);
  }
  for (KeyFrameId id : ids) map.UpdateConnections(id);
  return info;
}

LoadedMap DeserializeMap(const std::string& bytes, int covisibility_min_shared) {
  LoadedMap out;
  out.map = std::make_unique<Map>(covisibility_min_shared);
  out.info = DeserializeMapInto(bytes, out.map.get());
  return out;
}

void WriteMapFileBytes(const std::string& bytes, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      throw MapFileError("cannot write map file '" + tmp + "'");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw MapFileError("cannot rename '" + tmp + "' to '" + path + "'");
  }
}

void SaveMapFile(const Map& map, const MapFileInfo& info, const std::string& path) {
  WriteMapFileBytes(SerializeMap(map, info), path);
}

std::string ReadMapFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MapFileError("cannot open map file '" + path + "'");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) throw MapFileError("cannot read map file '" + path + "'");
  return bytes.str();
}

LoadedMap LoadMapFile(const std::string& path, int covisibility_min_shared) {
  const std::string bytes = ReadMapFileBytes(path);
  try {
    return DeserializeMap(bytes, covisibility_min_shared);
  } catch (const MapFileError& e) {
    throw MapFileError(path + ": " + e.what());
  }
}

}  // namespace evp::slam
