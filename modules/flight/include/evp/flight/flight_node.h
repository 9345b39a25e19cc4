#pragma once
/// The simulated drone on the bus: steps FlightSim in real time (or `speed` times faster),
/// publishes TELEMETRY (with command acknowledgements and link statistics) and GROUND_TRUTH,
/// takes MISSION_CMD and POSE, reports STATUS.
///
/// Threads: Run() spins the bus on a second thread whose callbacks only push decoded messages
/// into bounded drop-oldest queues; the calling thread owns the simulator and does all the work.

#include <atomic>
#include <cstdint>
#include <deque>
#include <string>

#include "evp/cmd_ack_t.hpp"
#include "evp/common/bounded_queue.h"
#include "evp/common/counters.h"
#include "evp/common/stop_token.h"
#include "evp/flight/flight_sim.h"
#include "evp/mission_cmd_t.hpp"
#include "evp/pose_t.hpp"
#include "evp/transport/bus.h"
#include "evp/transport/status_reporter.h"

namespace evp::flight {

struct FlightNodeOptions {
  double speed = 1.0;                ///< simulated seconds per wall-clock second; 0 = unpaced
  double telemetry_rate_hz = 50.0;   ///< TELEMETRY rate in simulated time (link config overrides)
  int ground_truth_every_steps = 2;  ///< GROUND_TRUTH every N simulation steps (2: 200 Hz)
  int max_acks_in_telemetry = 8;     ///< newest acknowledgements repeated in every TELEMETRY
  std::string mission_file = "";     ///< YAML mission (MissionSpec) configured at start-up
  bool start = false;                ///< start the configured mission at start-up
  bool enable_estimation = false;    ///< enable estimation at start-up
  double startup_delay_s = 1.0;      ///< simulated time before the start-up commands (GPS fix)
  double duration_s = 0.0;           ///< stop after this much simulated time; 0 = until stopped
  bool count_images = true;          ///< subscribe to IMAGE to count images sent (link statistics)
  transport::TransportOptions transport;
  FlightOptions flight;

  template <class V>
  void Fields(V& v) {
    v("speed", speed, "x real time, 0 = unpaced");
    v("telemetry_rate_hz", telemetry_rate_hz, "Hz");
    v("ground_truth_every_steps", ground_truth_every_steps, "steps");
    v("max_acks_in_telemetry", max_acks_in_telemetry, "");
    v("mission_file", mission_file, "");
    v("start", start, "");
    v("enable_estimation", enable_estimation, "");
    v("startup_delay_s", startup_delay_s, "s");
    v("duration_s", duration_s, "s");
    v("count_images", count_images, "");
    v("transport", transport, "");
    v("flight", flight, "");
  }
  void Check() const;
};

class FlightNode {
 public:
  /// Subscribes on `bus` (which must outlive the node). `start_utime`: simulation time of the
  /// first step, microseconds since the epoch. Throws ConfigError if mission_file is bad.
  FlightNode(const FlightNodeOptions& options, transport::Bus* bus, int64_t start_utime);

  /// Runs until `stop` (or duration_s). Returns within about 0.2 s of a stop request.
  void Run(const StopToken& stop);

  /// The node's own counters (published on STATUS): commands.*, poses.<verdict>, pacing.*.
  Counters& counters() { return status_.counters(); }
  int64_t telemetry_published() const { return telemetry_seq_; }
  int64_t ground_truth_published() const { return ground_truth_seq_; }
  /// The simulator; only between Run() calls or after Run() returned.
  const FlightSim& sim() const { return sim_; }

 private:
  void DrainInputs();
  void Acknowledge(const CommandAck& ack);
  void StartupCommands();
  void PublishTelemetry();
  void PublishGroundTruth();

  FlightNodeOptions options_;
  transport::Bus* bus_;
  FlightSim sim_;
  transport::StatusReporter status_;
  BoundedQueue<evp::mission_cmd_t> commands_{64, OverflowPolicy::kDropOldest};
  BoundedQueue<evp::pose_t> poses_{64, OverflowPolicy::kDropOldest};
  std::atomic<int64_t> images_seen_{0};
  std::optional<MissionSpec> startup_mission_;
  bool startup_done_ = false;
  std::deque<evp::cmd_ack_t> acks_;
  int64_t telemetry_seq_ = 0;
  int64_t ground_truth_seq_ = 0;
  double next_telemetry_s_ = 0;
};

}  // namespace evp::flight
