#include "render_flight.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "evp/common/options.h"
#include "evp/common/stats.h"

namespace evp::render {

namespace fs = std::filesystem;

void TelemetrySimOptions::Check() const {
  EVP_CONFIG_CHECK(rate_hz > 0.0 && rate_hz <= 1000.0, "telemetry.rate_hz must be in (0, 1000]");
  EVP_CONFIG_CHECK(range_noise_m >= 0.0 && baro_noise_m >= 0.0 && baro_drift_m_per_sqrt_s >= 0.0 &&
                       attitude_noise_deg >= 0.0 && std::isfinite(baro_bias_m),
                   "telemetry noise levels must be >= 0");
}

void CaptureOptions::Check() const {
  EVP_CONFIG_CHECK(fps > 0.0 && fps <= 1000.0, "capture.fps must be in (0, 1000]");
  EVP_CONFIG_CHECK(duration_s >= 0.0, "capture.duration_s must be >= 0");
  EVP_CONFIG_CHECK(exposure_s >= 0.0 && exposure_s <= 1.0 / fps,
                   "capture.exposure_s must be in [0, 1/fps]");
  EVP_CONFIG_CHECK(gain_variation >= 0.0 && gain_variation < 0.9,
                   "capture.gain_variation must be in [0, 0.9)");
  EVP_CONFIG_CHECK(gain_period_s > 0.0, "capture.gain_period_s must be > 0");
  EVP_CONFIG_CHECK(image_format == "png" || image_format == "jpg",
                   "capture.image_format must be png or jpg");
  EVP_CONFIG_CHECK(jpeg_quality >= 1 && jpeg_quality <= 100, "capture.jpeg_quality must be 1..100");
  EVP_CONFIG_CHECK(world_origin == "takeoff" || world_origin == "field",
                   "capture.world_origin must be takeoff or field");
}

void Scenario::Check() const {
  ground.Check();
  render.Check();
  trajectory.Check();
  telemetry.Check();
  capture.Check();
}

Scenario LoadScenario(const std::string& path) {
  Scenario s = LoadOptionsFile<Scenario>(path);
  std::string& image = s.ground.image_path;
  const std::string var = "$EVP_SHARED_DATA";
  if (image.rfind(var, 0) == 0) {
    const char* shared = std::getenv("EVP_SHARED_DATA");
    if (shared) {
      image = std::string(shared) + image.substr(var.size());
    } else {
      image = "../../../shared/data" + image.substr(var.size());  // repo next to shared/
    }
  }
  if (!image.empty() && fs::path(image).is_relative()) {
    image = (fs::path(path).parent_path() / image).lexically_normal().string();
  }
  return s;
}

namespace {

Eigen::Quaterniond Q(const Eigen::Matrix3d& r) { return Eigen::Quaterniond(r).normalized(); }

void Percentiles(std::vector<double> v, double* median, double* p95, double* max, double* mean) {
  if (v.empty()) return;
  *mean = Mean(v);
  *median = Median(v);
  *p95 = Percentile(v, 0.95);
  *max = *std::max_element(v.begin(), v.end());
}

std::ofstream Open(const fs::path& p) {
  std::ofstream f(p);
  if (!f) throw ConfigError(p.string() + ": cannot write");
  return f;
}

}  // namespace

RenderFlightStats RenderFlightDataset(const Scenario& sc, const std::string& out_dir,
                                      int max_frames,
                                      const std::function<void(int, int)>& progress) {
  sc.Check();
  const fs::path dir(out_dir);
  std::error_code ec;
  fs::create_directories(dir / "rgb", ec);
  if (ec) throw ConfigError(out_dir + ": cannot create the dataset folder: " + ec.message());

  const FlightPath flight(sc.trajectory);
  auto ground = GroundTexture::Load(sc.ground);
  Renderer renderer(ground, sc.render);
  const Eigen::Isometry3d body_from_camera = DownwardBodyFromCamera();
  const CaptureOptions& cap = sc.capture;
  const double duration =
      cap.duration_s > 0.0 ? std::min(cap.duration_s, flight.duration_s()) : flight.duration_s();
  int frames = int(std::floor(duration * cap.fps + 1e-9)) + 1;
  if (max_frames >= 0) frames = std::min(frames, max_frames);

  // World frame of the outputs: the field frame, or shifted so the take-off point (the ground
  // below the first pose) is the origin.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  if (cap.world_origin == "takeoff") {
    origin = flight.At(0.0).world_from_body.translation();
    origin.z() = 0.0;
  }

  std::ofstream rgb = Open(dir / "rgb.txt");
  std::ofstream gt = Open(dir / "groundtruth.txt");
  std::ofstream tel = Open(dir / "telemetry.txt");
  rgb << "# images of scenario '" << sc.name << "'\n# timestamp_s filename\n";
  gt << "# ground truth of scenario '" << sc.name << "': world_from_camera, world ENU ("
     << cap.world_origin << " origin)\n# timestamp_s tx ty tz qx qy qz qw\n";
  tel << "# telemetry of scenario '" << sc.name << "'\n"
      << "# range_m: height of the camera above the ground (range sensor, noisy); baro_alt_m: "
         "altitude above take-off (barometer: bias, drift, noise);\n"
      << "# q: attitude world_from_body (FLU body, ENU world, noisy)\n"
      << "# timestamp_s range_m baro_alt_m qw qx qy qz\n";

  RenderFlightStats stats;
  stats.ground = ground->description();
  stats.flight_s = (frames - 1) / cap.fps;
  stats.path_length_m = flight.length_m();
  std::vector<double> render_ms;
  double write_ms = 0.0;
  const std::vector<int> png_params = {cv::IMWRITE_PNG_COMPRESSION, 3};
  const std::vector<int> jpg_params = {cv::IMWRITE_JPEG_QUALITY, cap.jpeg_quality};
  char line[512];
  for (int i = 0; i < frames; ++i) {
    const double t = i / cap.fps;  // flight time
    RenderRequest req;
    req.world_from_camera = flight.At(t).world_from_body * body_from_camera;
    if (cap.exposure_s > 0.0) {
      req.has_exposure = true;
      req.world_from_camera_open =
          flight.At(t - 0.5 * cap.exposure_s).world_from_body * body_from_camera;
      req.world_from_camera_close =
          flight.At(t + 0.5 * cap.exposure_s).world_from_body * body_from_camera;
    }
    req.gain = 1.0 + cap.gain_variation * std::sin(2.0 * M_PI * t / cap.gain_period_s);
    req.frame_index = uint64_t(i);
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat image = renderer.Render(req);
    const auto t1 = std::chrono::steady_clock::now();
    render_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());

    std::snprintf(line, sizeof(line), "rgb/%06d.%s", i, cap.image_format.c_str());
    const std::string name = line;
    if (!cv::imwrite((dir / name).string(), image,
                     cap.image_format == "png" ? png_params : jpg_params)) {
      throw ConfigError((dir / name).string() + ": cannot write");
    }
    write_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    const double stamp = cap.start_time_s + t;
    std::snprintf(line, sizeof(line), "%.6f %s\n", stamp, name.c_str());
    rgb << line;
    const Eigen::Vector3d p = req.world_from_camera.translation() - origin;
    const Eigen::Quaterniond q = Q(req.world_from_camera.linear());
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", stamp, p.x(),
                  p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
    gt << line;
    if (progress) progress(i + 1, frames);
  }

  // Telemetry over the same time span.
  const TelemetrySimOptions& to = sc.telemetry;
  std::mt19937_64 rng(to.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  double bias = to.baro_bias_m;
  const double dt = 1.0 / to.rate_hz;
  for (int k = 0; k * dt <= stats.flight_s + 1e-9; ++k) {
    const double t = k * dt;
    const BodyState s = flight.At(t);
    const Eigen::Isometry3d world_from_camera = s.world_from_body * body_from_camera;
    bias += to.baro_drift_m_per_sqrt_s * std::sqrt(dt) * normal(rng);
    const double range = world_from_camera.translation().z() + to.range_noise_m * normal(rng);
    // Altitude above the take-off point, which is on the ground (z = 0).
    const double baro = s.world_from_body.translation().z() + bias + to.baro_noise_m * normal(rng);
    const double a = to.attitude_noise_deg * M_PI / 180.0;
    const Eigen::Vector3d noise(a * normal(rng), a * normal(rng), a * normal(rng));
    const double angle = noise.norm();
    Eigen::Matrix3d r = s.world_from_body.linear();
    if (angle > 0.0) r = r * Eigen::AngleAxisd(angle, noise / angle).toRotationMatrix();
    const Eigen::Quaterniond q = Q(r);
    std::snprintf(line, sizeof(line), "%.6f %.4f %.4f %.9f %.9f %.9f %.9f\n", cap.start_time_s + t,
                  range, baro, q.w(), q.x(), q.y(), q.z());
    tel << line;
    ++stats.telemetry_lines;
  }

  std::ofstream cam = Open(dir / "camera.yaml");
  cam << "# EVP camera options (evp::render::CameraIntrinsics): pinhole + radial-tangential\n"
      << OptionsToYaml(sc.render.camera) << "\n";
  std::ofstream scenario = Open(dir / "scenario.yaml");
  scenario << "# the effective scenario this dataset was rendered from\n"
           << OptionsToYaml(sc) << "\n";
  for (std::ofstream* f : {&rgb, &gt, &tel, &cam, &scenario}) {
    f->flush();
    if (!*f) throw ConfigError(out_dir + ": write failed");
  }
  stats.frames = frames;
  Percentiles(render_ms, &stats.render_ms_median, &stats.render_ms_p95, &stats.render_ms_max,
              &stats.render_ms_mean);
  stats.write_ms_mean = frames > 0 ? write_ms / frames : 0.0;
  return stats;
}

}  // namespace evp::render
