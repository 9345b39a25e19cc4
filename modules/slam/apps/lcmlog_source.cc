#include "lcmlog_source.h"

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "evp/image_t.hpp"
#include "evp/slam_node/image_decode.h"
#include "evp/slam_node/slam_node.h"
#include "evp/telemetry_t.hpp"

namespace evp::slam {
namespace {

template <class T>
bool Decode(const lcm::LogEvent* ev, T* msg) {
  try {
    return ev->datalen >= 0 && msg->decode(ev->data, 0, ev->datalen) == ev->datalen;
  } catch (...) {
    return false;
  }
}

std::unique_ptr<lcm::LogFile> Open(const std::string& path) {
  if (!LooksLikeLcmLog(path)) {
    throw camera::SourceError(path + ": not an LCM log (no such file, or no LCM event magic)");
  }
  auto log = std::make_unique<lcm::LogFile>(path, "r");
  if (!log->good()) throw camera::SourceError(path + ": cannot open the LCM log");
  return log;
}

// A raw payload must hold height rows of row_stride bytes, each at least width pixels wide.
bool RawSizeOk(const evp::image_t& m) {
  const int64_t channels = m.pixel_format == evp::image_t::PIXEL_GRAY8 ? 1 : 3;
  return m.width > 0 && m.height > 0 && m.row_stride >= m.width * channels &&
         static_cast<int64_t>(m.data.size()) >= static_cast<int64_t>(m.height) * m.row_stride;
}

}  // namespace

bool LooksLikeLcmLog(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char magic[4];
  if (!in.read(reinterpret_cast<char*>(magic), 4)) return false;
  return magic[0] == 0xED && magic[1] == 0xA1 && magic[2] == 0xDA && magic[3] == 0x01;
}

LcmLogSource::LcmLogSource(const LcmLogSourceOptions& options) : options_(options) {
  auto log = Open(options_.path);
  while (const lcm::LogEvent* ev = log->readNextEvent()) {
    if (ev->channel == options_.image_channel) {
      ++images_;
    } else if (!options_.telemetry_channel.empty() && ev->channel == options_.telemetry_channel) {
      evp::telemetry_t m;
      if (!Decode(ev, &m)) {
        counters_.Add("telemetry.undecodable");
        continue;
      }
      const Eigen::Quaterniond q(m.attitude_wxyz[0], m.attitude_wxyz[1], m.attitude_wxyz[2],
                                 m.attitude_wxyz[3]);
      if (!q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-3) {
        counters_.Add("telemetry.bad_attitude");
        continue;
      }
      telemetry_.push_back(slam_node::ToSlamTelemetry(m));
    }
  }
  if (images_ == 0) {
    throw camera::SourceError(options_.path + ": no event on channel '" + options_.image_channel +
                              "'");
  }
  log_ = Open(options_.path);
}

LcmLogSource::~LcmLogSource() = default;

camera::SourceStatus LcmLogSource::Next(camera::SourceFrame* frame, std::string* error) {
  while (const lcm::LogEvent* ev = log_->readNextEvent()) {
    if (ev->channel != options_.image_channel) continue;
    const int64_t index = next_index_++;
    evp::image_t m;
    if (!Decode(ev, &m)) {
      counters_.Add("image.undecodable");
      *error = "IMAGE event " + std::to_string(index) + ": undecodable image_t";
      return camera::SourceStatus::kSkip;
    }
    if (m.compression == evp::image_t::COMPRESSION_RAW && !RawSizeOk(m)) {
      counters_.Add("image.size_mismatch");
      *error = "IMAGE event " + std::to_string(index) + ": raw payload too small";
      return camera::SourceStatus::kSkip;
    }
    std::string why;
    cv::Mat image = slam_node::DecodeImageMessage(m, &why);
    if (image.empty()) {
      counters_.Add("image." + why);
      *error = "IMAGE event " + std::to_string(index) + ": " + why;
      return camera::SourceStatus::kSkip;
    }
    frame->image = image;
    frame->utime = m.header.utime;
    frame->index = index;
    frame->name = options_.image_channel + " #" + std::to_string(index);
    return camera::SourceStatus::kOk;
  }
  return camera::SourceStatus::kEnd;
}

std::string LcmLogSource::Describe() const {
  return "lcmlog " + options_.path + " (" + std::to_string(images_) + " images on " +
         options_.image_channel + ", " + std::to_string(telemetry_.size()) + " telemetry samples" +
         (options_.telemetry_channel.empty() ? "" : " on " + options_.telemetry_channel) + ")";
}

}  // namespace evp::slam
