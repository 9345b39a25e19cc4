#pragma once
/// evp-render-flight as a library: a scenario (ground, camera, flight, telemetry noise, capture)
/// rendered into an offline dataset folder in the TUM-like layout of docs/datasets.md.

#include <cstdint>
#include <functional>
#include <string>

#include "evp/render/flight_path.h"
#include "evp/render/ground_texture.h"
#include "evp/render/renderer.h"

namespace evp::render {

/// Noise of the simulated telemetry.txt.
struct TelemetrySimOptions {
  double rate_hz = 50.0;                  ///< telemetry lines per second
  double range_noise_m = 0.02;            ///< range sensor noise (1 sigma), m
  double baro_noise_m = 0.10;             ///< barometer white noise (1 sigma), m
  double baro_bias_m = 0.0;               ///< barometer bias at the start, m
  double baro_drift_m_per_sqrt_s = 0.01;  ///< barometer bias random walk, m/sqrt(s)
  double attitude_noise_deg = 0.2;        ///< attitude noise per axis (1 sigma), deg
  uint64_t seed = 7;
  template <class V>
  void Fields(V& v) {
    v("rate_hz", rate_hz, "Hz");
    v("range_noise_m", range_noise_m, "m");
    v("baro_noise_m", baro_noise_m, "m");
    v("baro_bias_m", baro_bias_m, "m");
    v("baro_drift_m_per_sqrt_s", baro_drift_m_per_sqrt_s, "m/sqrt(s)");
    v("attitude_noise_deg", attitude_noise_deg, "deg");
    v("seed", seed, "");
  }
  void Check() const;
};

/// How frames are taken and stored.
struct CaptureOptions {
  double fps = 30.0;                     ///< frame rate, Hz
  double duration_s = 0.0;               ///< 0 = the whole flight
  double exposure_s = 0.004;             ///< exposure time (motion blur), s; 0 = none
  double gain_variation = 0.0;           ///< relative exposure-gain swing (auto-exposure), 0..0.9
  double gain_period_s = 20.0;           ///< period of that swing, s
  std::string image_format = "png";      ///< png | jpg
  int jpeg_quality = 95;                 ///< for jpg
  double start_time_s = 0.0;             ///< timestamp of the first frame, s
  std::string world_origin = "takeoff";  ///< takeoff (origin below the first pose) | field
  template <class V>
  void Fields(V& v) {
    v("fps", fps, "Hz");
    v("duration_s", duration_s, "s");
    v("exposure_s", exposure_s, "s");
    v("gain_variation", gain_variation, "");
    v("gain_period_s", gain_period_s, "s");
    v("image_format", image_format, "png|jpg");
    v("jpeg_quality", jpeg_quality, "");
    v("start_time_s", start_time_s, "s");
    v("world_origin", world_origin, "takeoff|field");
  }
  void Check() const;
};

/// A scenario file.
struct Scenario {
  std::string name = "scenario";
  std::string description = "";
  GroundOptions ground;
  RenderOptions render;
  FlightPathOptions trajectory;
  TelemetrySimOptions telemetry;
  CaptureOptions capture;
  template <class V>
  void Fields(V& v) {
    v("name", name, "");
    v("description", description, "");
    v("ground", ground, "");
    v("render", render, "");
    v("trajectory", trajectory, "");
    v("telemetry", telemetry, "");
    v("capture", capture, "");
  }
  void Check() const;
};

/// Loads a scenario file. A relative ground.image_path is taken relative to the scenario file's
/// folder; a leading "$EVP_SHARED_DATA" is replaced by that environment variable when set.
Scenario LoadScenario(const std::string& path);

/// What a run produced.
struct RenderFlightStats {
  int frames = 0;
  int telemetry_lines = 0;
  double flight_s = 0.0, path_length_m = 0.0;
  double render_ms_mean = 0.0, render_ms_median = 0.0, render_ms_p95 = 0.0, render_ms_max = 0.0;
  double write_ms_mean = 0.0;
  std::string ground;  ///< description of the texture used
};

/// Renders the dataset into `out_dir` (created; existing files are overwritten). max_frames < 0
/// = all. `progress(frame, total)` is called after each frame when given. Throws ConfigError on
/// bad options or an unwritable folder.
RenderFlightStats RenderFlightDataset(const Scenario& scenario, const std::string& out_dir,
                                      int max_frames,
                                      const std::function<void(int, int)>& progress = {});

}  // namespace evp::render
