// Saved maps (evp/slam/data/map_file.h): a round trip keeps every keyframe, pose, keypoint,
// descriptor, point and observation; the covisibility graph comes back the same and the
// spanning tree valid; truncated, corrupt and inconsistent files are clear errors.
#include "evp/slam/data/map_file.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "evp/common/binary_io.h"

namespace evp::slam {
namespace {

// A keyframe with n keypoints on a grid, random descriptors, at x along the line.
std::unique_ptr<KeyFrame> MakeKeyFrame(int n, double x, std::mt19937* rng) {
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc(n, 32, CV_8U);
  for (int i = 0; i < n; ++i) {
    kps.emplace_back(cv::Point2f(10.5f + i % 40 * 15, 12.25f + i / 40 * 15), 31.0f,
                     static_cast<float>(i % 360), 0.001f * i, i % 8);
    for (int b = 0; b < 32; ++b) desc.at<uint8_t>(i, b) = static_cast<uint8_t>((*rng)() & 0xff);
  }
  auto kf = std::make_unique<KeyFrame>();
  kf->features = std::make_shared<Features>(kps, desc, ScaleLevels::Make(8, 1.2),
                                            PinholeIntrinsics{420, 421, 319.5, 189.5},
                                            ImageBounds{0, 640, 0, 380});
  kf->cam_from_world = Eigen::Translation3d(-x, 0.1 * x, 0) *
                       Eigen::AngleAxisd(0.05 * x, Eigen::Vector3d::UnitZ());
  kf->utime_us = 1'000'000 + static_cast<int64_t>(x * 1e5);
  kf->frame_id = FrameId(static_cast<int64_t>(10 * x));
  return kf;
}

// Six keyframes along a line; each point is seen by 2-4 consecutive keyframes; one keyframe
// erased in the middle (so saved ids have a gap) and a few points erased.
std::unique_ptr<Map> MakeMap() {
  std::mt19937 rng(7);
  auto owned = std::make_unique<Map>();
  Map& map = *owned;
  std::vector<KeyFrameId> kfs;
  for (int i = 0; i < 6; ++i) kfs.push_back(map.AddKeyFrame(MakeKeyFrame(200, i, &rng)));
  std::vector<int> next(6, 0);
  for (int p = 0; p < 300; ++p) {
    const int first = p % 5;
    const int span = 2 + p % 3;
    const MapPointId mp = map.AddMapPoint(Eigen::Vector3d(0.01 * p, -0.02 * p, 5 + 0.001 * p), kfs[first]);
    for (int k = first; k < std::min(6, first + span); ++k) map.AddObservation(kfs[k], next[k]++, mp);
    map.UpdatePoint(mp);
  }
  for (KeyFrameId id : kfs) map.UpdateConnections(id);
  EXPECT_TRUE(map.EraseKeyFrame(kfs[3]));
  const std::vector<MapPointId> ids = map.PointIds();
  for (std::size_t i = 0; i < ids.size(); i += 37) map.EraseMapPoint(ids[i]);
  for (KeyFrameId id : map.KeyFrameIds()) map.UpdateConnections(id);
  map.mutable_point(map.PointIds().front())->visible = 9;
  map.mutable_point(map.PointIds().front())->found = 4;
  return owned;
}

// Replaces the checksum after an edit, so that the edit itself is what the reader meets.
void Reseal(std::string* bytes) {
  const uint64_t h = Fnv1a64(bytes->data(), bytes->size() - 8);
  for (int i = 0; i < 8; ++i) (*bytes)[bytes->size() - 8 + i] = static_cast<char>((h >> (8 * i)) & 0xff);
}

std::string ErrorOf(const std::string& bytes) {
  try {
    DeserializeMap(bytes);
  } catch (const MapFileError& e) {
    return e.what();
  }
  return "";
}

TEST(MapFile, RoundTripKeepsEverything) {
  const std::unique_ptr<Map> owned = MakeMap();
  const Map& map = *owned;
  MapFileInfo info;
  info.world_frame = 0;
  info.saved_utime_us = 1234567;
  info.description = "test field, flight 3";
  const std::string bytes = SerializeMap(map, info);
  const LoadedMap loaded = DeserializeMap(bytes);
  ASSERT_TRUE(loaded.map);
  const Map& back = *loaded.map;
  EXPECT_EQ(loaded.info.world_frame, 0);
  EXPECT_EQ(loaded.info.saved_utime_us, 1234567);
  EXPECT_EQ(loaded.info.description, "test field, flight 3");
  ASSERT_EQ(back.NumKeyFrames(), map.NumKeyFrames());
  ASSERT_EQ(back.NumPoints(), map.NumPoints());
  // Ids are dense in saved order.
  const std::vector<KeyFrameId> old_kfs = map.KeyFrameIds(), new_kfs = back.KeyFrameIds();
  std::map<KeyFrameId, KeyFrameId> kf_to_new;
  for (std::size_t i = 0; i < old_kfs.size(); ++i) {
    EXPECT_EQ(new_kfs[i].value, static_cast<int64_t>(i));
    kf_to_new[old_kfs[i]] = new_kfs[i];
    const KeyFrame& a = *map.keyframe(old_kfs[i]);
    const KeyFrame& b = *back.keyframe(new_kfs[i]);
    EXPECT_TRUE(a.cam_from_world.matrix() == b.cam_from_world.matrix()) << "bit-exact pose";
    EXPECT_EQ(a.utime_us, b.utime_us);
    EXPECT_EQ(a.frame_id, b.frame_id);
    ASSERT_EQ(a.features->size(), b.features->size());
    EXPECT_EQ(a.features->intrinsics().fy, b.features->intrinsics().fy);
    EXPECT_EQ(a.features->scales().num_levels, b.features->scales().num_levels);
    EXPECT_EQ(a.features->bounds().max_y, b.features->bounds().max_y);
    for (int k = 0; k < a.features->size(); ++k) {
      EXPECT_EQ(a.features->keypoint(k).pt, b.features->keypoint(k).pt);
      EXPECT_EQ(a.features->keypoint(k).octave, b.features->keypoint(k).octave);
      EXPECT_EQ(a.features->keypoint(k).angle, b.features->keypoint(k).angle);
    }
    EXPECT_EQ(cv::norm(a.features->descriptors(), b.features->descriptors(), cv::NORM_HAMMING), 0);
    EXPECT_EQ(a.NumPoints(), b.NumPoints());
  }
  // Every point: same position and counters, observed by the same keypoints.
  for (const auto& [id, mp] : map.points()) {
    bool found = false;
    for (const auto& [kf, index] : mp->observations) {
      const MapPointId new_id = back.keyframe(kf_to_new.at(kf))->points[index];
      ASSERT_TRUE(new_id.valid());
      const MapPoint& q = *back.point(new_id);
      EXPECT_EQ(q.position_in_world, mp->position_in_world);
      EXPECT_EQ(q.NumObservations(), mp->NumObservations());
      EXPECT_EQ(q.visible, mp->visible);
      EXPECT_EQ(q.found, mp->found);
      EXPECT_EQ(q.reference_keyframe, kf_to_new.at(mp->reference_keyframe));
      EXPECT_EQ(q.max_distance, mp->max_distance);
      EXPECT_EQ(cv::norm(q.descriptor, mp->descriptor, cv::NORM_HAMMING), 0);
      found = true;
    }
    EXPECT_TRUE(found);
  }
  // Covisibility recomputed: the same weights; spanning tree: parents earlier, root first.
  EXPECT_EQ(back.root(), new_kfs.front());
  for (std::size_t i = 0; i < old_kfs.size(); ++i) {
    const KeyFrame& a = *map.keyframe(old_kfs[i]);
    const KeyFrame& b = *back.keyframe(new_kfs[i]);
    ASSERT_EQ(a.covisibility.size(), b.covisibility.size());
    for (const auto& [other, weight] : a.covisibility) EXPECT_EQ(b.covisibility.at(kf_to_new.at(other)), weight);
    if (i > 0) {
      ASSERT_TRUE(b.parent.valid()) << "keyframe " << i;
      EXPECT_LT(b.parent, b.id);
      EXPECT_TRUE(back.keyframe(b.parent)->children.count(b.id));
    }
  }
  // Saving the loaded map gives the same map again (ids now dense, the rest equal).
  const LoadedMap again = DeserializeMap(SerializeMap(back, loaded.info));
  EXPECT_EQ(SerializeMap(*again.map, loaded.info), SerializeMap(back, loaded.info));
}

TEST(MapFile, LoadingIntoAMapReplacesItOnlyWhenTheFileIsGood) {
  const std::unique_ptr<Map> saved = MakeMap();
  const std::string bytes = SerializeMap(*saved, {});
  Map map;
  std::vector<cv::KeyPoint> kps(3, cv::KeyPoint(5, 5, 31));
  auto kf = std::make_unique<KeyFrame>();
  kf->features = std::make_shared<Features>(kps, cv::Mat::zeros(3, 32, CV_8U), ScaleLevels::Make(8, 1.2),
                                            PinholeIntrinsics{420, 420, 320, 190}, ImageBounds{0, 640, 0, 380});
  map.AddKeyFrame(std::move(kf));
  std::string corrupt = bytes;
  corrupt[bytes.size() / 3] ^= 1;
  EXPECT_THROW(DeserializeMapInto(corrupt, &map), MapFileError);
  EXPECT_EQ(map.NumKeyFrames(), 1) << "a bad file leaves the map as it was";
  DeserializeMapInto(bytes, &map);
  EXPECT_EQ(map.NumKeyFrames(), saved->NumKeyFrames());
  EXPECT_EQ(map.NumPoints(), saved->NumPoints());
  EXPECT_EQ(map.KeyFrameIds().front().value, 0);
}

TEST(MapFile, EmptyMapRoundTrips) {
  const Map empty;
  const LoadedMap back = DeserializeMap(SerializeMap(empty, {}));
  EXPECT_EQ(back.map->NumKeyFrames(), 0);
  EXPECT_EQ(back.info.world_frame, 1);
}

TEST(MapFile, DamagedBytesAreClearErrors) {
  const std::string good = SerializeMap(*MakeMap(), {});
  EXPECT_NE(ErrorOf("").find("truncated"), std::string::npos);
  EXPECT_NE(ErrorOf(good.substr(0, good.size() / 2)).find("truncated"), std::string::npos);
  EXPECT_NE(ErrorOf(good + "x").find("trailing bytes"), std::string::npos);
  std::string magic = good;
  magic[0] = 'X';
  EXPECT_NE(ErrorOf(magic).find("wrong magic"), std::string::npos);
  std::string version = good;
  version[8] = 2;
  EXPECT_NE(ErrorOf(version).find("version 2"), std::string::npos);
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  EXPECT_NE(ErrorOf(flipped).find("checksum"), std::string::npos);
}

TEST(MapFile, InconsistentContentIsRejectedEvenWithAValidChecksum) {
  const std::string good = SerializeMap(*MakeMap(), {});
  // The last 12 payload bytes are the last observation of the last point: keyframe id, index.
  const std::size_t obs = good.size() - 8 - 12;
  std::string index = good;
  index[obs + 8] = static_cast<char>(0xff);  // index 255 + ... -> beyond the 200 keypoints
  index[obs + 9] = static_cast<char>(0x7f);
  Reseal(&index);
  EXPECT_NE(ErrorOf(index).find("out of range"), std::string::npos) << ErrorOf(index);
  std::string kf = good;
  kf[obs] = 0x55;  // keyframe id 0x55 was never saved
  Reseal(&kf);
  EXPECT_NE(ErrorOf(kf).find("unknown keyframe"), std::string::npos) << ErrorOf(kf);
  // A NaN in the first keyframe's pose (after header 20, frame 4 + time 8 + desc 4 + text,
  // keyframe count 4, id, frame id, utime 24 bytes).
  std::string nan = good;
  const std::size_t pose = 20 + 4 + 8 + 4 + 4 + 24;
  const double not_a_number = std::nan("");
  std::memcpy(&nan[pose], &not_a_number, 8);
  Reseal(&nan);
  EXPECT_NE(ErrorOf(nan).find("non-finite pose"), std::string::npos) << ErrorOf(nan);
  // A count far beyond the file.
  std::string count = good;
  count[20 + 4 + 8 + 4] = static_cast<char>(0xff);
  count[20 + 4 + 8 + 4 + 3] = static_cast<char>(0x7f);
  Reseal(&count);
  EXPECT_NE(ErrorOf(count).find("needs more bytes"), std::string::npos) << ErrorOf(count);
}

TEST(MapFile, FilesAreWrittenWholeAndErrorsNameThePath) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "evp-map-file-test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "field.evpmap").string();
  const std::unique_ptr<Map> owned = MakeMap();
  const Map& map = *owned;
  SaveMapFile(map, {}, path);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_EQ(LoadMapFile(path).map->NumPoints(), map.NumPoints());
  try {
    LoadMapFile((dir / "missing.evpmap").string());
    ADD_FAILURE() << "no error";
  } catch (const MapFileError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.evpmap"), std::string::npos);
  }
  { std::ofstream(path, std::ios::trunc) << "EVPMAP"; }
  try {
    LoadMapFile(path);
    ADD_FAILURE() << "no error";
  } catch (const MapFileError& e) {
    EXPECT_NE(std::string(e.what()).find("field.evpmap: bad map: truncated"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SaveMapFile(map, {}, (dir / "no-such-dir" / "x.evpmap").string()), MapFileError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace evp::slam
