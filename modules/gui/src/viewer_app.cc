#include "evp/gui/viewer_app.h"

#include <mrpt/gui/CDisplayWindow3D.h>
#include <mrpt/img/CImage.h>
#include <mrpt/opengl/CFBORender.h>
#include <mrpt/system/CObserver.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <mutex>
#include <vector>

#include "evp/common/channels.h"
#include "evp/common/log.h"
#include "evp/common/time.h"

namespace evp::gui {
namespace {

// Tracks the window size (the panels are drawn pixel-exact at it) and queues the keys pressed,
// so that none is lost when two come within one render period (MRPT's keyHit() keeps only the
// last). Called on MRPT's GUI thread.
class WindowObserver : public mrpt::system::CObserver {
 public:
  WindowObserver(int width, int height) : width_(width), height_(height) {}
  int width() const { return width_; }
  int height() const { return height_; }
  /// The keys pressed since the last call, oldest first.
  std::vector<int> TakeKeys() {
    std::lock_guard<std::mutex> lock(keys_mutex_);
    std::vector<int> out(keys_.begin(), keys_.end());
    keys_.clear();
    return out;
  }

 protected:
  void OnEvent(const mrpt::system::mrptEvent& e) override {
    if (e.isOfType<mrpt::gui::mrptEventWindowResize>()) {
      const auto& r = static_cast<const mrpt::gui::mrptEventWindowResize&>(e);
      if (r.new_width >= 64 && r.new_height >= 64) {
        width_ = static_cast<int>(r.new_width);
        height_ = static_cast<int>(r.new_height);
      }
    } else if (e.isOfType<mrpt::gui::mrptEventWindowChar>()) {
      const auto& c = static_cast<const mrpt::gui::mrptEventWindowChar&>(e);
      std::lock_guard<std::mutex> lock(keys_mutex_);
      if (keys_.size() < kMaxQueuedKeys) keys_.push_back(c.char_code);
    }
  }

 private:
  static constexpr std::size_t kMaxQueuedKeys = 64;
  std::atomic<int> width_, height_;
  std::mutex keys_mutex_;
  std::deque<int> keys_;
};

}  // namespace

void ViewerOptions::Check() const {
  transport.Check();
  model.Check();
  window.Check();
  EVP_CONFIG_CHECK(first_command_id > 0, "first_command_id must be > 0");
}

ViewerApp::ViewerApp(const ViewerOptions& options)
    : options_(options),
      model_(options.model),
      bus_(std::make_unique<transport::Bus>(options.transport)),
      builder_(options.window, Title()),
      commands_(options.first_command_id) {
  using transport::RxInfo;
  bus_->Subscribe<evp::pose_t>(channels::kPose, [this](const evp::pose_t& m, const RxInfo& rx) {
    model_.OnPose(m, rx.recv_utime);
  });
  bus_->Subscribe<evp::body_state_t>(
      channels::kGroundTruth,
      [this](const evp::body_state_t& m, const RxInfo& rx) {
        model_.OnGroundTruth(m, rx.recv_utime);
      },
      200);
  bus_->Subscribe<evp::slam_map_t>(
      channels::kSlamMap,
      [this](const evp::slam_map_t& m, const RxInfo& rx) { model_.OnSlamMap(m, rx.recv_utime); },
      4);
  bus_->Subscribe<evp::slam_status_t>(channels::kSlamStatus,
                                      [this](const evp::slam_status_t& m, const RxInfo& rx) {
                                        model_.OnSlamStatus(m, rx.recv_utime);
                                      });
  bus_->Subscribe<evp::telemetry_t>(
      channels::kTelemetry,
      [this](const evp::telemetry_t& m, const RxInfo& rx) { model_.OnTelemetry(m, rx.recv_utime); },
      100);
  // STATUS of every node of this vehicle.
  bus_->Subscribe<evp::node_status_t>(channels::kStatus,
                                      [this](const evp::node_status_t& m, const RxInfo& rx) {
                                        model_.OnNodeStatus(m, rx.recv_utime);
                                      });
  if (options_.watch_images) {
    bus_->Subscribe<evp::image_t>(
        channels::kImage,
        [this](const evp::image_t& m, const RxInfo& rx) { model_.OnImage(m, rx.recv_utime); }, 8);
  }
  spdlog::info("listening on {} (vehicle '{}')", bus_->url(), options_.transport.vehicle_id);
}

ViewerApp::~ViewerApp() { StopBusThread(); }

std::string ViewerApp::Title() const {
  return "EVP base station  -  vehicle " + (options_.transport.vehicle_id.empty()
                                                ? std::string("(default)")
                                                : options_.transport.vehicle_id);
}

void ViewerApp::StartBusThread() {
  bus_thread_ = std::thread([this] { bus_->SpinUntil(bus_stop_, 50); });
}

void ViewerApp::StopBusThread() {
  bus_stop_.RequestStop();
  if (bus_thread_.joinable()) bus_thread_.join();
}

int64_t ViewerApp::SendCommand(int8_t type) {
  evp::mission_cmd_t cmd;
  {
    std::lock_guard<std::mutex> lock(command_mutex_);
    cmd = commands_.Make(type, WallTimeUs());
  }
  if (!bus_->Publish(channels::kMissionCmd, cmd)) {
    spdlog::error("cannot publish MISSION_CMD #{}", cmd.command_id);
    return 0;
  }
  model_.OnCommandSent(cmd.command_id, type, WallTimeUs());
  spdlog::info("sent MISSION_CMD #{} {}", cmd.command_id, CommandTypeName(type));
  return cmd.command_id;
}

int ViewerApp::RunWindow(const StopToken& stop) {
  const WindowOptions& w = options_.window;
  const char* display = std::getenv("DISPLAY");
  if (display == nullptr || *display == '\0') {
    spdlog::error("no X display (DISPLAY is not set): use --headless-snapshot, or xvfb-run");
    return 1;
  }
  auto win = mrpt::gui::CDisplayWindow3D::Create(Title(), w.width, w.height);
  if (!win->isOpen()) {
    spdlog::error("cannot open the window on display {}", display);
    return 1;
  }
  WindowObserver size(w.width, w.height);
  size.observeBegin(*win);
  win->setMinRange(0.05f);
  win->setMaxRange(20000.0f);
  ViewFit fit;
  win->setCameraPointingToPoint(0, 0, 0);
  win->setCameraZoom(static_cast<float>(fit.distance_m));
  win->setCameraAzimuthDeg(static_cast<float>(fit.azimuth_deg));
  win->setCameraElevationDeg(static_cast<float>(fit.elevation_deg));
  StartBusThread();
  double fitted_distance_m = 0.0;  // 0 = not framed yet
  std::array<double, 3> fitted_target{0, 0, 0};
  const auto period =
      std::chrono::microseconds(static_cast<int64_t>(std::llround(1e6 / w.render_rate_hz)));
  while (!stop.StopRequested() && win->isOpen()) {
    const int64_t now = WallTimeUs();
    model_.Tick(now);
    bool refit = false;
    for (const int key : size.TakeKeys()) {
      if (auto type = CommandForKey(key)) {
        SendCommand(*type);
      } else if (key == 'f' || key == 'F') {
        refit = true;
      }
    }
    auto snap = model_.Snapshot(now);
    // Build outside the lock, swap inside it.
    mrpt::opengl::COpenGLScene::Ptr scene = builder_.Build(*snap, size.width(), size.height());
    // Frame the flight at the start and again whenever it has outgrown the view (15 % larger
    // or its centre moved by a tenth of the viewing distance)
    // (or on 'f'); the user's azimuth and elevation are kept.
    if (snap->has_pose || snap->has_truth_camera) {
      const ViewFit f = FitView(*snap);
      const double moved_m =
          std::hypot(f.target_m[0] - fitted_target[0], f.target_m[1] - fitted_target[1],
                     f.target_m[2] - fitted_target[2]);
      if (refit || fitted_distance_m <= 0 || f.distance_m > 1.15 * fitted_distance_m ||
          moved_m > 0.1 * fitted_distance_m) {
        fitted_target = f.target_m;
        win->setCameraPointingToPoint(f.target_m[0], f.target_m[1], f.target_m[2]);
        win->setCameraZoom(static_cast<float>(f.distance_m));
        fitted_distance_m = f.distance_m;
      }
    }
    {
      mrpt::opengl::COpenGLScene::Ptr& shown = win->get3DSceneAndLock();
      shown.swap(scene);
      win->unlockAccess3DScene();
    }
    win->forceRepaint();
    scene.reset();  // the previous scene dies here, outside the lock
    stop.WaitFor(period);
  }
  spdlog::info(stop.StopRequested() ? "stop requested" : "window closed");
  StopBusThread();
  size.observeEnd(*win);
  win.reset();
  return 0;
}

int ViewerApp::RunSnapshot(const StopToken& stop, const std::string& path, double after_s) {
  StartBusThread();
  const int64_t deadline = MonotonicUs() + static_cast<int64_t>(after_s * 1e6);
  const auto period = std::chrono::microseconds(100000);
  while (!stop.StopRequested() && MonotonicUs() < deadline) {
    model_.Tick(WallTimeUs());
    stop.WaitFor(std::min<std::chrono::microseconds>(
        period, std::chrono::microseconds(std::max<int64_t>(0, deadline - MonotonicUs()))));
  }
  StopBusThread();
  const int64_t now = WallTimeUs();
  model_.Tick(now);
  auto snap = model_.Snapshot(now);
  const WindowOptions& w = options_.window;
  auto scene = builder_.Build(*snap, w.width, w.height);
  try {
    mrpt::opengl::CFBORender render(static_cast<unsigned>(w.width),
                                    static_cast<unsigned>(w.height));
    const ViewFit f = FitView(*snap);
    auto& cam = render.getCamera(*scene);
    cam.setPointingAt(static_cast<float>(f.target_m[0]), static_cast<float>(f.target_m[1]),
                      static_cast<float>(f.target_m[2]));
    cam.setZoomDistance(static_cast<float>(f.distance_m));
    cam.setAzimuthDegrees(static_cast<float>(f.azimuth_deg));
    cam.setElevationDegrees(static_cast<float>(f.elevation_deg));
    mrpt::img::CImage img;
    render.render_RGB(*scene, img);
    if (!img.saveToFile(path)) {
      spdlog::error("cannot write {}", path);
      return 1;
    }
  } catch (const std::exception& e) {
    spdlog::error("off-screen rendering failed: {}", e.what());
    return 1;
  }
  spdlog::info("snapshot written to {}", path);
  return 0;
}

}  // namespace evp::gui
