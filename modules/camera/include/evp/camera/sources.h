#pragma once
/// Opening image sources: dataset folders, video files, V4L2 devices and network streams.
///
///   evp::camera::SourceOptions o;
///   o.path = "/data/kitti/07";                 // type "auto": layout detected
///   auto source = evp::camera::OpenImageSource(o);   // throws SourceError if it cannot open
///   evp::camera::SourceFrame f;
///   std::string why;
///   for (;;) {
///     auto st = source->Next(&f, &why);
///     if (st == SourceStatus::kOk) Use(f.image, f.utime);
///     else if (st == SourceStatus::kSkip) Warn(why);       // corrupt file: go on
///     else break;                                         // kEnd, or kError (why says why)
///   }
///
/// Folder layouts (type "auto" tries them in this order):
/// - "kitti": `image_0/` (else `image_2/`) and `times.txt` (seconds from the sequence start).
/// - "tum":   `rgb.txt`, lines `timestamp_s relative/path`, '#' comments.
/// - "euroc": `cam0/data.csv` (also `mav0/cam0/` or the cam0 folder itself), lines
///            `timestamp_ns,filename` with images in `cam0/data/`.
/// - "folder": every image file (png jpg jpeg bmp pgm ppm tif tiff) in natural sort order,
///            utime = index / folder_fps.
/// Dataset timestamps are kept as they are (SourceFrame::utime); datasets with relative times
/// (KITTI) start at 0.
///
/// Other types: "video" (a file cv::VideoCapture/FFmpeg reads; utime from the stream position),
/// "v4l2" (a device path /dev/videoN or an index; utime = wall time at capture), "url" (http://,
/// https://, rtsp://: MJPEG or H.264 streams such as smartphone camera apps serve; wall time),
/// "sim" (`path` = an evp-render-flight scenario file: its scripted flight rendered by evp_render
/// at the scenario's capture fps, utime = flight time; only in builds with modules/render).

#include <memory>
#include <string>
#include <vector>

#include "evp/camera/image_source.h"
#include "evp/common/options.h"

namespace evp::camera {

/// What to open and how.
struct SourceOptions {
  /// auto | folder | kitti | tum | euroc | video | v4l2 | url | sim. "auto" picks from `path`:
  /// a URL scheme -> url, /dev/video* or a number -> v4l2, a directory -> its layout,
  /// a .yaml/.yml file -> sim (a scenario), another file -> video.
  std::string type = "auto";
  /// Folder, video file, device (/dev/video0 or 0) or URL.
  std::string path = "";
  /// Start again at the first image at the end (folders and video files).
  bool loop = false;
  /// Frame rate used for timestamps of plain folders (which have none), Hz.
  double folder_fps = 30.0;
  /// Requested capture size and rate of a V4L2 device; 0 = the device's default.
  int device_width = 0;   ///< pixels
  int device_height = 0;  ///< pixels
  double device_fps = 0;  ///< Hz
  /// Network streams: time allowed to connect, and to wait for one frame, seconds.
  double open_timeout_s = 10.0;
  double read_timeout_s = 5.0;
  /// Live sources: consecutive failed reads before the source is declared gone (kError).
  int max_read_failures = 5;

  template <class V>
  void Fields(V& v) {
    v("type", type, "auto|folder|kitti|tum|euroc|video|v4l2|url|sim");
    v("path", path, "folder, file, device or URL");
    v("loop", loop, "");
    v("folder_fps", folder_fps, "Hz");
    v("device_width", device_width, "px, 0 = device default");
    v("device_height", device_height, "px, 0 = device default");
    v("device_fps", device_fps, "Hz, 0 = device default");
    v("open_timeout_s", open_timeout_s, "s");
    v("read_timeout_s", read_timeout_s, "s");
    v("max_read_failures", max_read_failures, "");
  }
  void Check() const;
};

/// Opens the source `options` describe. Throws SourceError with a message naming the path and
/// the reason when it cannot be opened (missing folder, empty folder, bad index file, no
/// device, unreachable URL); ConfigError for invalid options.
std::unique_ptr<ImageSource> OpenImageSource(const SourceOptions& options);

/// The folder layout found at `dir` ("kitti", "tum", "euroc", "folder"), or "" if `dir` is not
/// a directory.
std::string DetectFolderLayout(const std::string& dir);

/// One image of a dataset folder, as listed by its index (or the directory).
struct DatasetEntry {
  std::string path;   ///< absolute or relative to the working directory
  int64_t utime = 0;  ///< dataset time, microseconds
};

/// The images of a dataset folder in order, with their timestamps; `layout` "" = detect.
/// Throws SourceError if the folder or its index cannot be read or lists no image.
std::vector<DatasetEntry> ListDataset(const std::string& dir, const std::string& layout = "",
                                      double folder_fps = 30.0);

}  // namespace evp::camera
