#pragma once
/// `jointnet bench latency`: one realtime run of the full system through the launcher with one
/// transport / QoS choice, beside a same-run Fast DDS ping-pong (jointnet-pingpong) with the same
/// profile, QoS variant, message types and real-time settings (the floor), and the latency
/// analysis of the plant's trace (jointnet/deploy/analysis/latency.hpp): per hop and whole loop
/// latency, tick jitter, missed ticks and lost samples. The QoS variant reaches every node, the
/// launcher and the ping-pong on their command lines (--qos-variant), never the environment.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "jointnet/deploy/launcher/node_commands.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/node/realtime.hpp"

namespace jointnet::deploy {

/// What `jointnet bench latency` takes.
struct LatencyBenchOptions {
  std::string transport = "udp";  ///< udp (the product's default profile) | shm | datasharing
  std::string reliability = "reliable";  ///< reliable | best-effort
  double duration_s = 10.0;              ///< realtime run length (s), in (0, 3600]
  std::filesystem::path out = "jointnet-bench-latency";
  std::optional<int> domain;       ///< nullopt: $JOINTNET_DOMAIN, else 100 + pid % 100
  std::string robot;               ///< robot YAML (empty: the default robot)
  node::RealtimeOptions realtime;  ///< plant, agents and ping-pong
  int pingpong_count = 5000;       ///< measured round trips
  std::string experiment = "step";
  std::string
      integrator;  ///< the plant's --integrator (cvode | arkode-erk; "": the plant's default)
  std::string slow_agent;  ///< "J:US": test hook, agent J busy-waits US µs per tick
  bool no_plots = false;
  bool quiet = false;
  /// A deployment (`--deploy FILE`, jointnet/deploy/placement/netns.hpp): its participant
  /// profile replaces the transport's, and every node runs where node_command puts it (the
  /// ping-pong's ping where the plant runs, its pong where agent 1 runs). Empty: this host.
  std::string deploy_profile;
  NodeCommand node_command;
  std::string secure;  ///< --secure DIR: DDS-Security for every node and the ping-pong ("": off)
  /// How the run's gains are designed (`--design-method` ...; the default: the paper's LMI).
  designer::DesignChoice design;
};

/// The participant profile and loop QoS variant of a transport × reliability choice
/// (deploy/qos/jointnet_qos.xml, "Loop variants").
struct QosChoice {
  std::string profile;  ///< shm_only | udp_only | shm_udp
  std::string variant;  ///< reliable (the default state_*/command_* profiles), best_effort, ...
};
/// shm → shm_only, udp → udp_only, datasharing → shm_only with a data-sharing variant;
/// best-effort → the best-effort variant. With `secure`, shm and datasharing use shm_udp (the
/// default profile before session 8) instead of shm_only (the data still goes through shared
/// memory, discovery over UDP loopback): with shm_only, Fast DDS 2.9.1's security handshake between
/// one pair of the six participants never finished in 2-4 of 6 secure runs (bench/RESULTS.md,
/// session 7). Throws ConfigError naming --transport / --reliability on another value.
QosChoice qos_choice(const std::string& transport, const std::string& reliability,
                     bool secure = false);

/// "J:US" → (J, US). Throws ConfigError naming --slow-agent unless 1 ≤ J ≤ n and
/// 0 ≤ US ≤ 1000000.
std::pair<int, int> parse_slow_agent(const std::string& text, int num_joints);

/// Checks the options (duration, real-time settings, --slow-agent syntax, transport and
/// reliability); throws ConfigError naming the option and the value.
void validate(const LatencyBenchOptions& options);

/// What a latency bench produced.
struct LatencyBenchResult {
  nlohmann::json report;            ///< latency.json
  std::filesystem::path json_path;  ///< where latency.json was written
  std::vector<std::string> plots;   ///< the PNGs written (names in `out`)
};

/// Runs the bench and writes latency.json (and the plots unless no_plots) into options.out.
/// Throws ConfigError on bad options, Interrupted on Ctrl-C, jointnet::Error when the
/// ping-pong or the run fails.
LatencyBenchResult run_latency_bench(const LatencyBenchOptions& options);

/// Prints the table of a latency.json.
void print_latency_table(std::ostream& out, const nlohmann::json& report);

/// The machine a measurement ran on: nproc, CPU model, load average, kernel, euid, date (UTC).
nlohmann::json machine_json();

/// The "plant" section of latency.json: the plant's own figures from its JSON summary.
nlohmann::json plant_section(const nlohmann::json& plant_summary);

/// The same-run floor: {"p50": the mean of the ping-pong p50s before and after the loop} (the
/// one before alone if the one after has none; null if neither).
nlohmann::json bracketed_floor(const nlohmann::json& before_rtt, const nlohmann::json& after_rtt);

/// The loop p50 over the floor's p50, or null if either is not a number.
nlohmann::json latency_ratio(double loop_p50_us, const nlohmann::json& pingpong_rtt);

}  // namespace jointnet::deploy
