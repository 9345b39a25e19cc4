// Video files, V4L2 devices and network streams through cv::VideoCapture (FFmpeg / V4L2).
#include "capture_source.h"

#include <sys/stat.h>

#include <opencv2/videoio.hpp>

#include <cmath>

#include "dataset_source.h"
#include "evp/common/time.h"

namespace evp::camera {

namespace {

bool PathExists(const std::string& p) {
  struct stat st {};
  return stat(p.c_str(), &st) == 0;
}

}  // namespace

CaptureSource::CaptureSource(Kind kind, const SourceOptions& options)
    : kind_(kind), options_(options) {
  Open();
}

CaptureSource::~CaptureSource() = default;

void CaptureSource::Open() {
  cap_ = std::make_unique<cv::VideoCapture>();
  const std::string& path = options_.path;
  bool ok = false;
  if (kind_ == Kind::kVideo) {
    if (!PathExists(path)) throw SourceError("no such video file: " + path);
    ok = cap_->open(path, cv::CAP_FFMPEG) || cap_->open(path, cv::CAP_ANY);
    if (!ok) throw SourceError("cannot open video file " + path + " (not a video FFmpeg reads?)");
  } else if (kind_ == Kind::kDevice) {
    std::string dev = path;
    if (!dev.empty() && dev.find_first_not_of("0123456789") == std::string::npos) {
      dev = "/dev/video" + dev;
    }
    device_path_ = dev;
    if (!PathExists(dev)) throw SourceError("no such V4L2 device: " + dev);
    ok = cap_->open(dev, cv::CAP_V4L2);
    if (!ok) throw SourceError("cannot open V4L2 device " + dev + " (busy, or not a capture device?)");
    if (options_.device_width > 0) cap_->set(cv::CAP_PROP_FRAME_WIDTH, options_.device_width);
    if (options_.device_height > 0) cap_->set(cv::CAP_PROP_FRAME_HEIGHT, options_.device_height);
    if (options_.device_fps > 0) cap_->set(cv::CAP_PROP_FPS, options_.device_fps);
  } else {
    const std::vector<int> params = {
        cv::CAP_PROP_OPEN_TIMEOUT_MSEC, static_cast<int>(options_.open_timeout_s * 1000),
        cv::CAP_PROP_READ_TIMEOUT_MSEC, static_cast<int>(options_.read_timeout_s * 1000)};
    ok = cap_->open(path, cv::CAP_FFMPEG, params);
    if (!ok) {
      throw SourceError("cannot open stream " + path +
                        " (unreachable, wrong URL, or not MJPEG/RTSP video FFmpeg reads)");
    }
  }
  fps_ = cap_->get(cv::CAP_PROP_FPS);
  if (!(fps_ > 0 && fps_ < 1000)) fps_ = 0;
  const double n = cap_->get(cv::CAP_PROP_FRAME_COUNT);
  frame_count_ = (kind_ == Kind::kVideo && n > 0) ? static_cast<int64_t>(n) : -1;
  position_ = 0;
}

std::string CaptureSource::Describe() const {
  switch (kind_) {
    case Kind::kVideo:
      return "video file " + options_.path + " (" + cap_->getBackendName() + ", " +
             std::to_string(frame_count_) + " frames" + (options_.loop ? ", looping)" : ")");
    case Kind::kDevice:
      return "V4L2 device " + device_path_;
    case Kind::kStream:
      break;
  }
  return "stream " + options_.path + " (" + cap_->getBackendName() + ")";
}

SourceStatus CaptureSource::Next(SourceFrame* frame, std::string* error) {
  cv::Mat img;
  bool ok = false;
  try {
    ok = cap_->read(img) && !img.empty();
  } catch (const cv::Exception& e) {
    ok = false;
  }
  if (!ok && kind_ == Kind::kVideo) {
    if (!options_.loop || position_ == 0) return SourceStatus::kEnd;
    // Reopen: seeking is unreliable across containers.
    loop_offset_us_ += SecondsToUsRounded(static_cast<double>(position_) / (fps_ > 0 ? fps_ : options_.folder_fps));
    try {
      Open();
    } catch (const SourceError& e) {
      *error = e.what();
      return SourceStatus::kError;
    }
    ok = cap_->read(img) && !img.empty();
    if (!ok) return SourceStatus::kEnd;
  }
  if (!ok) {
    if (kind_ == Kind::kDevice && !PathExists(device_path_)) {
      *error = "V4L2 device " + device_path_ + " disappeared";
      return SourceStatus::kError;
    }
    if (++failures_ >= options_.max_read_failures) {
      *error = Describe() + ": no frame in " + std::to_string(failures_) +
               " reads, giving up (disconnected?)";
      return SourceStatus::kError;
    }
    *error = Describe() + ": read failed (" + std::to_string(failures_) + " in a row)";
    return SourceStatus::kSkip;
  }
  failures_ = 0;
  if (!To8Bit(&img)) {
    *error = "unsupported pixel layout from " + Describe();
    return SourceStatus::kSkip;
  }
  frame->image = img;
  frame->index = position_;
  if (kind_ == Kind::kVideo) {
    const double fps = fps_ > 0 ? fps_ : options_.folder_fps;
    frame->utime = loop_offset_us_ + SecondsToUsRounded(static_cast<double>(position_) / fps);
    frame->name = options_.path + "#" + std::to_string(position_);
  } else {
    frame->utime = WallTimeUs();
    frame->name = options_.path;
  }
  ++position_;
  return SourceStatus::kOk;
}

}  // namespace evp::camera
