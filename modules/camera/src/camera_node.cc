// The camera node: source -> pipeline -> IMAGE, with MISSION_CMD configure.
#include "evp/camera/camera_node.h"

#include <thread>

#include "evp/common/channels.h"
#include "evp/common/log.h"
#include "evp/common/time.h"

namespace evp::camera {

void CameraNodeOptions::Check() const {
  source.Check();
  image.Check();
  EVP_CONFIG_CHECK(fps >= 0 && fps <= 1000, "fps must be in 0..1000 (0 = as fast as possible)");
  EVP_CONFIG_CHECK(timestamps == "wall" || timestamps == "source" || timestamps == "raw",
                   "timestamps must be wall|source|raw");
  EVP_CONFIG_CHECK(max_images >= 0, "max_images must be >= 0");
  EVP_CONFIG_CHECK(status_period_s > 0, "status_period_s must be > 0");
  EVP_CONFIG_CHECK(!node_name.empty(), "node_name is empty");
  transport.Check();
}

void FillImageMessage(const EncodedImage& image, evp::image_t* msg) {
  msg->width = image.width;
  msg->height = image.height;
  msg->row_stride = image.row_stride;
  msg->pixel_format = static_cast<int8_t>(image.pixel_format);
  msg->compression = static_cast<int8_t>(image.compression);
  msg->exposure_us = 0;
  msg->data = image.data;
  msg->size = static_cast<int32_t>(msg->data.size());
}

std::optional<std::string> ApplyCameraConfig(const evp::camera_config_t& c, ImageOptions* image,
                                             double* fps) {
  ImageOptions next = *image;
  double next_fps = *fps;
  if (c.width < 0 || c.height < 0 || (c.width == 0) != (c.height == 0)) {
    return "width and height must both be > 0 (or both 0 to keep " + std::to_string(image->width) +
           "x" + std::to_string(image->height) + ")";
  }
  if (c.width > 0) {
    next.width = c.width;
    next.height = c.height;
  }
  if (!(c.fps >= 0 && c.fps <= 1000)) return "fps must be in 0..1000 (0 keeps the current rate)";
  if (c.fps > 0) next_fps = c.fps;
  switch (c.colour_space) {
    case 0: break;
    case evp::image_t::PIXEL_GRAY8: next.colour = "gray"; break;
    case evp::image_t::PIXEL_BGR8: next.colour = "bgr"; break;
    case evp::image_t::PIXEL_RGB8: next.colour = "rgb"; break;
    default: return "unknown colour_space " + std::to_string(c.colour_space);
  }
  switch (c.compression) {
    case evp::image_t::COMPRESSION_RAW: next.compression = "raw"; break;
    case evp::image_t::COMPRESSION_JPEG: next.compression = "jpeg"; break;
    default: return "unknown compression " + std::to_string(c.compression);
  }
  if (c.jpeg_quality != 0) next.jpeg_quality = c.jpeg_quality;
  try {
    next.Check();
  } catch (const ConfigError& e) {
    return std::string(e.what());
  }
  *image = next;
  *fps = next_fps;
  return std::nullopt;
}

CameraNode::CameraNode(const CameraNodeOptions& options, transport::Bus* bus,
                       std::unique_ptr<ImageSource> source)
    : options_(options),
      bus_(bus),
      source_(std::move(source)),
      reporter_(bus, options.node_name, SecondsToUs(options.status_period_s)),
      pipeline_(options.image),
      pacer_(options.fps),
      wanted_image_(options.image),
      wanted_fps_(options.fps),
      current_image_(options.image),
      current_fps_(options.fps) {
  options_.Check();
  bus_->Subscribe<evp::mission_cmd_t>(
      channels::kMissionCmd,
      [this](const evp::mission_cmd_t& cmd, const transport::RxInfo& rx) { OnMissionCmd(cmd, rx); });
}

CameraNode::~CameraNode() = default;

std::string CameraNode::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_error_;
}

ImageOptions CameraNode::image_options() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return current_image_;
}

double CameraNode::fps() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return current_fps_;
}

void CameraNode::OnMissionCmd(const evp::mission_cmd_t& cmd, const transport::RxInfo&) {
  if (cmd.type != evp::mission_cmd_t::TYPE_CONFIGURE || !cmd.has_camera) return;
  std::optional<std::string> refused;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    refused = ApplyCameraConfig(cmd.camera, &wanted_image_, &wanted_fps_);
    if (!refused) pending_ = true;
  }
  if (refused) {
    counters().Add("configure.refused");
    reporter_.Event(evp::node_status_t::LEVEL_WARN,
                    "refused MISSION_CMD " + std::to_string(cmd.command_id) + ": " + *refused);
  } else {
    counters().Add("configure.accepted");
  }
  reporter_.Ack(cmd.command_id, !refused, refused.value_or(""));
  reporter_.Publish();
}

void CameraNode::ApplyPending() {
  ImageOptions image;
  double fps = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!pending_) return;
    pending_ = false;
    image = wanted_image_;
    fps = wanted_fps_;
  }
  pipeline_.Configure(image);  // checked when accepted
  if (fps != pacer_.rate()) pacer_.SetRate(fps);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    current_image_ = image;
    current_fps_ = fps;
  }
  reporter_.Event(evp::node_status_t::LEVEL_OK,
                  "camera now " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                      " " + image.colour + " " + image.compression + " q" +
                      std::to_string(image.jpeg_quality) + " at " +
                      (fps > 0 ? std::to_string(fps) + " Hz" : std::string("full speed")));
}

CameraNode::Result CameraNode::Run(const StopToken& stop) {
  StopToken spin_stop;
  std::thread spinner([&] { bus_->SpinUntil(spin_stop, 50); });
  spdlog::info("publishing {} on {}", source_->Describe(), bus_->Channel(channels::kImage));

  RateLimiter skip_log(2000000);
  Result result = Result::kStopped;
  SourceFrame frame;
  EncodedImage encoded;
  evp::image_t msg;
  std::string error;
  int64_t first_source_utime = 0;
  int64_t start_wall_utime = 0;
  bool first = true;
  while (!stop.StopRequested()) {
    ApplyPending();
    const int64_t delay_us = pacer_.NextDelayUs(MonotonicUs());
    if (delay_us > 0 && stop.WaitFor(std::chrono::microseconds(delay_us))) break;
    const SourceStatus st = source_->Next(&frame, &error);
    const int64_t capture_wall = WallTimeUs();
    if (st == SourceStatus::kEnd) {
      result = Result::kEnd;
      break;
    }
    if (st == SourceStatus::kError) {
      counters().Add("source.error");
      reporter_.Event(evp::node_status_t::LEVEL_ERROR, "source failed: " + error);
      std::lock_guard<std::mutex> lock(mutex_);
      last_error_ = error;
      result = Result::kSourceError;
      break;
    }
    if (st == SourceStatus::kSkip) {
      counters().Add("source.skipped");
      int64_t suppressed = 0;
      if (skip_log.Allow(&suppressed)) {
        spdlog::warn("skipped: {}{}", error,
                     suppressed > 0 ? " (+" + std::to_string(suppressed) + " more)" : "");
      }
      continue;
    }
    if (!pipeline_.Process(frame.image, &encoded, &error)) {
      counters().Add("pipeline.error");
      if (skip_log.Allow()) spdlog::warn("cannot process {}: {}", frame.name, error);
      continue;
    }
    if (first) {
      first_source_utime = frame.utime;
      start_wall_utime = capture_wall;
      first = false;
    }
    FillImageMessage(encoded, &msg);
    msg.header.seq = published_.load();
    msg.header.utime = options_.timestamps == "raw" ? frame.utime
                       : options_.timestamps == "source"
                           ? start_wall_utime + (frame.utime - first_source_utime)
                           : capture_wall;
    msg.header.frame_id = options_.frame_id;
    if (bus_->Publish(channels::kImage, msg)) {
      ++published_;
    } else {
      counters().Add("tx.failed");
    }
    reporter_.MaybePublish();
    if (options_.max_images > 0 && published_.load() >= options_.max_images) {
      result = Result::kMaxImages;
      break;
    }
  }
  if (stop.StopRequested() && result != Result::kSourceError) result = Result::kStopped;
  reporter_.Publish();
  spin_stop.RequestStop();
  spinner.join();
  return result;
}

}  // namespace evp::camera
