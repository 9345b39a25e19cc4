// evp-camera: publishes images from a folder, video, V4L2 device or stream on IMAGE.
#include <cstdio>
#include <cstring>
#include <iostream>
#include <thread>
#include <string>

#include "evp/camera/camera_node.h"
#ifdef EVP_CAMERA_HAS_GT
#include "evp/body_state_t.hpp"
#include "evp/camera/ground_truth_camera.h"
#endif
#include "evp/common/command_line.h"
#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/time.h"

namespace {

constexpr const char* kUsage = R"(usage: evp-camera [options]
  --config FILE        YAML options (unknown keys are errors); flags below override it
  --source PATH        folder, video file, /dev/videoN or URL (http://, rtsp://)
  --source-type T      auto|folder|kitti|tum|euroc|video|v4l2|url (default auto)
  --loop               start again at the end of a folder or video
  --fps HZ             publication rate, 0 = as fast as possible (default 30)
  --width PX --height PX   output size (default 640x380)
  --colour C           gray|bgr|rgb (default gray)
  --compression C      jpeg|raw (default jpeg)
  --jpeg-quality Q     1..100 (default 90)
  --timestamps T       wall|source (default wall)
  --max-images N       stop after N images (0 = no limit)
  --frame-id NAME      header.frame_id (default camera)
  --lcm-url URL        LCM URL (default $LCM_DEFAULT_URL)
  --vehicle-id ID      vehicle suffix of the channels
  --log-level L        trace|debug|info|warn|error
  --print-config       print the effective config and exit
Exit status: 0 done (source ended, max images, SIGINT); 1 the source failed while running;
2 bad options; 3 the source cannot be opened; 4 the bus cannot be opened.
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace evp;
  const StopToken stop = InstallShutdownHandlers();  // first: a SIGINT during start-up stops cleanly too
  camera::CameraNodeOptions options;
  CommandLine cli("evp-camera", kUsage);
  cli.Value("--source", "source.path");
  cli.Value("--source-type", "source.type");
  cli.Switch("--loop", "source.loop");
  cli.Value("--fps", "fps");
  cli.Value("--width", "image.width");
  cli.Value("--height", "image.height");
  cli.Value("--colour", "image.colour");
  cli.Value("--compression", "image.compression");
  cli.Value("--jpeg-quality", "image.jpeg_quality");
  cli.Value("--timestamps", "timestamps");
  cli.Value("--max-images", "max_images");
  cli.Value("--frame-id", "frame_id");
  cli.Value("--lcm-url", "transport.lcm_url");
  cli.Value("--vehicle-id", "transport.vehicle_id");
  if (const std::optional<int> code = cli.Setup(argc, argv, &options)) return *code;

  std::unique_ptr<transport::Bus> bus;
  try {
    bus = std::make_unique<transport::Bus>(options.transport);
  } catch (const std::exception& e) {
    std::cerr << "evp-camera: " << e.what() << "\n";
    return 4;
  }
  std::unique_ptr<camera::ImageSource> source;
  std::shared_ptr<camera::PoseFeed> feed;  // "ground_truth": the simulator's camera poses
  try {
    if (options.source.type == "ground_truth") {
#ifdef EVP_CAMERA_HAS_GT
      // The closed-loop simulated camera: source.path is a GroundTruthCameraOptions file; the
      // images follow the simulator's true camera pose on GROUND_TRUTH (simulation time).
      const auto gt = LoadOptionsFile<camera::GroundTruthCameraOptions>(options.source.path);
      std::cout << "# ground-truth camera\n" << OptionsToYaml(gt) << "\n" << std::flush;
      feed = std::make_shared<camera::PoseFeed>();
      bus->Subscribe<evp::body_state_t>(
          channels::kGroundTruth, [feed](const evp::body_state_t& m, const transport::RxInfo&) {
            Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
            const double* q = m.camera_orientation_wxyz;
            pose.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
            pose.translation() = Eigen::Vector3d(m.camera_position_m[0], m.camera_position_m[1],
                                                 m.camera_position_m[2]);
            feed->Push(m.header.utime, pose);
          });
      source = std::make_unique<camera::GroundTruthCamera>(gt, feed);
      // Closing the feed on stop ends the source's wait for the simulator.
      std::thread([stop, feed] {
        while (!stop.WaitFor(std::chrono::milliseconds(200))) {
        }
        feed->Close();
      }).detach();
#else
      throw camera::SourceError("source type 'ground_truth' needs modules/render in the build");
#endif
    } else {
      source = camera::OpenImageSource(options.source);
    }
  } catch (const std::exception& e) {
    std::cerr << "evp-camera: cannot open the source: " << e.what() << "\n";
    return 3;
  }
  camera::CameraNode node(options, bus.get(), std::move(source));
  const int64_t t0 = MonotonicUs();
  const camera::CameraNode::Result result = node.Run(stop);
  const double run_s = UsToSeconds(MonotonicUs() - t0);
  const int64_t skipped = node.counters().Get("source.skipped");
  std::cout << "evp-camera: published " << node.images_published() << " images ("
            << skipped << " skipped)\n"
            << "images_published: " << node.images_published() << "\n"
            << "run_seconds: " << run_s << "\n"
            << "publish_rate_hz: " << (run_s > 0 ? node.images_published() / run_s : 0.0) << "\n"
            << std::flush;
  if (result == camera::CameraNode::Result::kSourceError) {
    std::cerr << "evp-camera: source failed: " << node.last_error() << "\n";
    return 1;
  }
  return 0;
}
