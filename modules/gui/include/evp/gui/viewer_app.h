#pragma once
/// evp-viewer as a library class: the Bus on its own thread feeding a ViewerModel, and either
/// the MRPT window (render loop, keyboard commands) or an off-screen snapshot.

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/gui/mission_commands.h"
#include "evp/gui/scene_builder.h"
#include "evp/gui/viewer_model.h"
#include "evp/transport/bus.h"

namespace evp::gui {

/// Every option of evp-viewer (YAML keys: transport, model, window, ...).
struct ViewerOptions {
  transport::TransportOptions transport;
  ViewerModelOptions model;
  WindowOptions window;
  int64_t first_command_id = 1;  ///< id of the first MISSION_CMD this viewer sends (> 0)
  bool watch_images = true;      ///< subscribe to IMAGE for its rate and gaps (costs bandwidth)

  template <class V>
  void Fields(V& v) {
    v("transport", transport, "");
    v("model", model, "");
    v("window", window, "");
    v("first_command_id", first_command_id, "");
    v("watch_images", watch_images, "");
  }
  void Check() const;
};

/// See the file comment. Construct, then call one of the Run* methods once.
class ViewerApp {
 public:
  /// Opens the bus (throws transport::TransportError) and subscribes.
  explicit ViewerApp(const ViewerOptions& options);
  ~ViewerApp();
  ViewerApp(const ViewerApp&) = delete;
  ViewerApp& operator=(const ViewerApp&) = delete;

  /// Shows the window until it is closed or `stop` is requested. Returns the exit code.
  int RunWindow(const StopToken& stop);

  /// Listens for `after_s` seconds (or until `stop`), then renders the scene off-screen into
  /// the PNG `path`. Returns the exit code (0 if the image was written).
  int RunSnapshot(const StopToken& stop, const std::string& path, double after_s);

  /// Sends MISSION_CMD of `type` (mission_cmd_t::TYPE_*) with the next id; returns the id or
  /// 0 if publishing failed. Any thread.
  int64_t SendCommand(int8_t type);

  ViewerModel& model() { return model_; }

 private:
  void StartBusThread();
  void StopBusThread();
  std::string Title() const;

  ViewerOptions options_;
  ViewerModel model_;
  std::unique_ptr<transport::Bus> bus_;
  SceneBuilder builder_;
  std::mutex command_mutex_;
  CommandSequencer commands_;
  StopToken bus_stop_;
  std::thread bus_thread_;
};

}  // namespace evp::gui
