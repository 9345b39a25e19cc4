// "sim" source: renders a scenario's scripted flight with evp_render.
#include "sim_source.h"

#include <cmath>

#include "dataset_source.h"
#include "evp/render/flight_path.h"
#include "evp/render/renderer.h"
#include "render_flight.h"

namespace evp::camera {

namespace {

class SimSource : public ImageSource {
 public:
  SimSource(const SourceOptions& options, render::Scenario scenario)
      : path_(options.path),
        loop_(options.loop),
        scenario_(std::move(scenario)),
        renderer_(render::GroundTexture::Load(scenario_.ground), scenario_.render),
        flight_(scenario_.trajectory),
        body_from_camera_(render::DownwardBodyFromCamera()) {
    fps_ = scenario_.capture.fps;
    double duration = flight_.duration_s();
    if (scenario_.capture.duration_s > 0) duration = std::min(duration, scenario_.capture.duration_s);
    frames_ = static_cast<int64_t>(std::floor(duration * fps_)) + 1;
  }

  SourceStatus Next(SourceFrame* frame, std::string* error) override {
    if (next_ >= frames_) {
      if (!loop_) return SourceStatus::kEnd;
      next_ = 0;
      ++loops_;
    }
    const int64_t i = next_++;
    const double t = static_cast<double>(i) / fps_;
    render::RenderRequest req;
    req.world_from_camera = flight_.At(t).world_from_body * body_from_camera_;
    const double exposure = scenario_.capture.exposure_s;
    if (exposure > 0) {
      req.has_exposure = true;
      req.world_from_camera_open = flight_.At(std::max(0.0, t - exposure / 2)).world_from_body * body_from_camera_;
      req.world_from_camera_close = flight_.At(t + exposure / 2).world_from_body * body_from_camera_;
    }
    req.frame_index = static_cast<uint64_t>(loops_ * frames_ + i);
    try {
      frame->image = renderer_.Render(req);
    } catch (const std::exception& e) {
      *error = std::string("render failed: ") + e.what();
      return SourceStatus::kSkip;
    }
    if (!To8Bit(&frame->image)) {
      *error = "renderer gave an unsupported pixel layout";
      return SourceStatus::kSkip;
    }
    const double span_s = static_cast<double>(frames_) / fps_;
    frame->utime = SecondsToUsRounded(scenario_.capture.start_time_s + t + static_cast<double>(loops_) * span_s);
    frame->index = i;
    frame->name = scenario_.name + "#" + std::to_string(i);
    return SourceStatus::kOk;
  }

  std::string Describe() const override {
    return "sim scenario " + scenario_.name + " (" + path_ + ", " + std::to_string(frames_) +
           " frames at " + std::to_string(fps_) + " Hz" + (loop_ ? ", looping)" : ")");
  }
  double NominalFps() const override { return fps_; }
  int64_t Size() const override { return frames_; }

 private:
  std::string path_;
  bool loop_;
  render::Scenario scenario_;
  render::Renderer renderer_;
  render::FlightPath flight_;
  Eigen::Isometry3d body_from_camera_;
  double fps_ = 30.0;
  int64_t frames_ = 0;
  int64_t next_ = 0;
  int64_t loops_ = 0;
};

}  // namespace

std::unique_ptr<ImageSource> OpenSimSource(const SourceOptions& options) {
  try {
    return std::make_unique<SimSource>(options, render::LoadScenario(options.path));
  } catch (const SourceError&) {
    throw;
  } catch (const std::exception& e) {
    throw SourceError("cannot open sim scenario " + options.path + ": " + e.what());
  }
}

}  // namespace evp::camera
