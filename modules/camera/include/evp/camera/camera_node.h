#pragma once
/// The camera process: pulls images from an ImageSource, runs the ImagePipeline, publishes
/// evp::image_t on IMAGE, and applies MISSION_CMD CONFIGURE camera settings while running.
///
///   CameraNodeOptions o = LoadOptionsFile<CameraNodeOptions>("camera.yaml");
///   transport::Bus bus(o.transport);
///   CameraNode node(o, &bus, OpenImageSource(o.source));
///   CameraNode::Result r = node.Run(InstallShutdownHandlers());
///
/// MISSION_CMD TYPE_CONFIGURE with has_camera: width/height (both > 0), fps (> 0),
/// colour_space (image_t.PIXEL_*), compression (image_t.COMPRESSION_*, applied as given) and
/// jpeg_quality (1..100) replace the current settings from the next image on; a zero
/// width/height/fps/colour_space/jpeg_quality keeps the current value. Intrinsics are not the
/// camera node's business. Each such command is acknowledged (accepted, or refused with a
/// reason) in the node_status_t the node publishes on STATUS (StatusReporter), immediately and
/// then at 1 Hz with the counters.

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "evp/camera/image_source.h"
#include "evp/camera/pipeline.h"
#include "evp/camera/sources.h"
#include "evp/common/stop_token.h"
#include "evp/image_t.hpp"
#include "evp/mission_cmd_t.hpp"
#include "evp/transport/bus.h"
#include "evp/transport/status_reporter.h"

namespace evp::camera {

/// Everything evp-camera reads from its YAML file.
struct CameraNodeOptions {
  SourceOptions source;
  ImageOptions image;
  /// Publication rate, Hz; 0 = as fast as possible.
  double fps = 30.0;
  /// image_t.header.frame_id.
  std::string frame_id = "camera";
  /// header.utime: "wall" = wall time at capture; "source" = the source's own timestamps
  /// (dataset time) shifted so that the first image is at the start time; "raw" = the source's
  /// timestamps unchanged (the simulator's clock for the ground_truth source).
  std::string timestamps = "wall";
  /// Stop after this many published images; 0 = no limit.
  int64_t max_images = 0;
  /// node_status_t period, seconds.
  double status_period_s = 1.0;
  /// Node name in STATUS.
  std::string node_name = "evp-camera";
  transport::TransportOptions transport;

  template <class V>
  void Fields(V& v) {
    v("source", source, "");
    v("image", image, "");
    v("fps", fps, "Hz, 0 = as fast as possible");
    v("frame_id", frame_id, "");
    v("timestamps", timestamps, "wall|source|raw");
    v("max_images", max_images, "0 = no limit");
    v("status_period_s", status_period_s, "s");
    v("node_name", node_name, "");
    v("transport", transport, "");
  }
  void Check() const;
};

/// Converts a pipeline output to the message (header filled by the caller).
void FillImageMessage(const EncodedImage& image, evp::image_t* msg);

/// Applies a camera_config_t to the current settings (rules in the file comment). Returns the
/// reason if it is refused (the settings are then unchanged).
std::optional<std::string> ApplyCameraConfig(const evp::camera_config_t& config,
                                             ImageOptions* image, double* fps);

/// See the file comment. Run() is called once, from one thread.
class CameraNode {
 public:
  enum class Result {
    kEnd,          ///< the source has no more images
    kStopped,      ///< stop was requested
    kMaxImages,    ///< max_images published
    kSourceError,  ///< the source failed (device vanished, stream lost): last_error()
  };

  /// Subscribes to MISSION_CMD on `bus` (which must outlive the node).
  CameraNode(const CameraNodeOptions& options, transport::Bus* bus,
             std::unique_ptr<ImageSource> source);
  ~CameraNode();

  /// Publishes until the source ends or fails, max_images, or `stop`. Spins the bus on a
  /// thread of its own meanwhile (MISSION_CMD).
  Result Run(const StopToken& stop);

  int64_t images_published() const { return published_.load(); }
  /// Node counters: source.skipped, source.error, pipeline.error, tx.failed, configure.*.
  Counters& counters() { return reporter_.counters(); }
  transport::StatusReporter& reporter() { return reporter_; }
  std::string last_error() const;
  /// The settings in force (any thread).
  ImageOptions image_options() const;
  double fps() const;

 private:
  void OnMissionCmd(const evp::mission_cmd_t& cmd, const transport::RxInfo& rx);
  void ApplyPending();

  CameraNodeOptions options_;
  transport::Bus* bus_;
  std::unique_ptr<ImageSource> source_;
  transport::StatusReporter reporter_;
  ImagePipeline pipeline_;
  Pacer pacer_;
  std::atomic<int64_t> published_{0};

  mutable std::mutex mutex_;        // guards the members below
  ImageOptions wanted_image_;       // settings after the latest accepted CONFIGURE
  double wanted_fps_;
  bool pending_ = false;
  ImageOptions current_image_;
  double current_fps_;
  std::string last_error_;
};

}  // namespace evp::camera
