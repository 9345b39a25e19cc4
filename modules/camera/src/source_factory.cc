// OpenImageSource: picks and opens the source SourceOptions describe.
#include <filesystem>

#include "capture_source.h"
#include "dataset_source.h"
#ifdef EVP_CAMERA_HAS_SIM
#include "sim_source.h"
#endif
#include "evp/camera/sources.h"

namespace evp::camera {

namespace {

bool HasScheme(const std::string& p) {
  for (const char* s : {"http://", "https://", "rtsp://", "rtsps://", "rtmp://", "udp://", "tcp://"}) {
    if (p.rfind(s, 0) == 0) return true;
  }
  return false;
}

bool IsDevice(const std::string& p) {
  return p.rfind("/dev/video", 0) == 0 ||
         (!p.empty() && p.find_first_not_of("0123456789") == std::string::npos);
}

}  // namespace

void SourceOptions::Check() const {
  static const char* kTypes[] = {"auto", "folder", "kitti", "tum", "euroc", "video", "v4l2", "url", "sim", "ground_truth"};
  bool known = false;
  for (const char* t : kTypes) known = known || type == t;
  EVP_CONFIG_CHECK(known, "source.type '" + type +
                              "' is not one of auto|folder|kitti|tum|euroc|video|v4l2|url|sim|ground_truth");
  EVP_CONFIG_CHECK(!path.empty(), "source.path is empty");
  EVP_CONFIG_CHECK(folder_fps > 0, "source.folder_fps must be > 0");
  EVP_CONFIG_CHECK(device_width >= 0 && device_height >= 0 && device_fps >= 0,
                   "source.device_width/height/fps must be >= 0");
  EVP_CONFIG_CHECK(open_timeout_s > 0 && read_timeout_s > 0, "source timeouts must be > 0");
  EVP_CONFIG_CHECK(max_read_failures >= 1, "source.max_read_failures must be >= 1");
}

std::unique_ptr<ImageSource> OpenImageSource(const SourceOptions& options) {
  options.Check();
  std::string type = options.type;
  const std::string& path = options.path;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (type == "auto") {
    if (HasScheme(path)) {
      type = "url";
    } else if (IsDevice(path)) {
      type = "v4l2";
    } else if (fs::is_directory(path, ec)) {
      type = DetectFolderLayout(path);
    } else if (fs::exists(path, ec) &&
               (fs::path(path).extension() == ".yaml" || fs::path(path).extension() == ".yml")) {
      type = "sim";  // a scenario file
    } else if (fs::exists(path, ec)) {
      type = "video";
    } else {
      throw SourceError("no such file or folder: " + path);
    }
  }
  if (type == "folder" || type == "kitti" || type == "tum" || type == "euroc") {
    return std::make_unique<DatasetSource>(path, type, ListDataset(path, type, options.folder_fps),
                                           options.loop);
  }
  if (type == "video") return std::make_unique<CaptureSource>(CaptureSource::Kind::kVideo, options);
  if (type == "v4l2") return std::make_unique<CaptureSource>(CaptureSource::Kind::kDevice, options);
  if (type == "url") {
    if (!HasScheme(path)) throw SourceError("not a stream URL (http://, rtsp://, ...): " + path);
    return std::make_unique<CaptureSource>(CaptureSource::Kind::kStream, options);
  }
#ifdef EVP_CAMERA_HAS_SIM
  return OpenSimSource(options);  // "sim": a scenario rendered by evp_render
#else
  throw SourceError("source type 'sim' is not available in this build (built without modules/render)");
#endif
}

}  // namespace evp::camera
