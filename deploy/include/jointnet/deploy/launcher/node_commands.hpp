#pragma once
/// How the launcher starts the nodes of a phase: what it is told (LaunchOptions) and the command
/// line of each child, built from typed options (node::NodeOptions::to_args()). A setting reaches
/// a child on its command line only, never through the environment. Pure functions.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "jointnet/node/options.hpp"

namespace jointnet::deploy {

/// What a phase does when an agent ends while the plant runs (issue 12).
enum class OnFault : std::uint8_t {
  kDefault,   ///< kContinue in realtime, kStop in lockstep (on_fault_policy)
  kContinue,  ///< the rest runs on: the plant's drive watchdog holds the joint in its safe law
  kStop       ///< the run fails (the agent's log tail in the error)
};
/// Parses "continue" or "stop"; throws ConfigError naming `option` and the value otherwise.
OnFault parse_on_fault(const std::string& text, const std::string& option = "--on-fault");

/// A fault injected into a phase (`jointnet run --kill-agent J@S` / `--restart-agent J@S`).
struct AgentEvent {
  int joint = 0;      ///< 1..n
  double at_s = 0.0;  ///< wall seconds after the phase's plant process started (>= 0)
};
/// Parses "J@S" (J an integer >= 1, S a finite number of seconds >= 0); throws ConfigError naming
/// `option` and the value otherwise. The joint's upper bound is checked by the launcher.
AgentEvent parse_agent_event(const std::string& text, const std::string& option);

/// Where and how a node runs (LaunchOptions::node_command): (node, its command line on this host)
/// -> the command line that runs it.
using NodeCommand =
    std::function<std::vector<std::string>(const std::string& node, std::vector<std::string> argv)>;

/// What the launcher passes to the nodes of every phase.
struct LaunchOptions {
  std::string robot;               ///< robot YAML: --robot of the designer and the plant
  std::string mode = "realtime";   ///< the plant's --mode: realtime | lockstep
  double feedforward = 0.0;        ///< the designer's --feedforward f (u_ff = f Kpm r)
  bool ideal_sensors = false;      ///< the plant's --ideal-sensors
  int lockstep_timeout_ms = 5000;  ///< the plant's --lockstep-timeout-ms (ms)
  int setup_timeout_s = 30;        ///< discovery and set-up time allowed per phase (s)
  /// How long a node may take to exit after SIGTERM before it gets SIGKILL (ms); a deployment
  /// whose nodes are containers sets more (podman's own exit, on a loaded host).
  int stop_grace_ms = 3000;
  /// The phases' processes (issue 14): "once" (one set for every phase: lockstep only),
  /// "per-phase" (fresh processes per phase) or "auto" (once where it fits; processes_once()).
  std::string processes = "auto";
  /// The options every node shares, passed with NodeOptions::to_args(): `domain` (nullopt: the
  /// launcher picks one, see pick_domain), `qos_file` and `profile` (every node and the
  /// launcher's own participant), `qos_variant`, `realtime` and `dds_event_low` (the agents and
  /// the plant: the designer has no loop endpoints and no periodic thread; `dds_event_low` is
  /// --dds-event-thread, false = keep by default in every mode, dds/event_thread.hpp says why).
  /// `impair` and `quiet` are ignored:
  /// the impairment is per node kind (below) and the launcher decides which node is quiet.
  node::NodeOptions nodes;
  std::string impair_agents;  ///< --impair of every agent ("" = off; dds::parse_impairment syntax)
  std::string impair_plant;   ///< --impair of the plant ("" = off)
  std::vector<std::string> agent_args;     ///< appended to every jointnet-agent command line
  std::vector<std::string> plant_args;     ///< appended to the jointnet-plant command line
  std::vector<std::string> designer_args;  ///< appended to the jointnet-designer command line
  /// Extra arguments of agent `joint` (1..n), appended after agent_args; may be empty.
  std::function<std::vector<std::string>(int joint)> agent_args_for;
  bool quiet = false;  ///< no progress output (warnings still go to stderr)
  /// An agent that ends while the plant runs: kContinue records the fault (PhaseRun::faults) and
  /// lets the phase run on, kStop fails it; kDefault: continue in realtime, stop in lockstep.
  /// kContinue in lockstep is refused (the lockstep plant waits for every joint's command).
  OnFault on_fault = OnFault::kDefault;
  /// Fault injection, in every phase: SIGKILL to agent J's process group at S (kill_agents), and
  /// a fresh agent J started at S (restart_agents; only if agent J has ended by then). Needs
  /// on_fault continue (the default in realtime).
  std::vector<AgentEvent> kill_agents;
  std::vector<AgentEvent> restart_agents;
  /// Where and how a node runs: given the node ("agent<J>", "plant" or "designer") and its
  /// command line on this host, the command line that runs it there, e.g. behind `ip netns exec
  /// NS`, or as a container of an image (jointnet/deploy/placement/); empty (the default): on
  /// this host, as it is.
  NodeCommand node_command;
};

/// Checks what the launcher would otherwise pass on to a node that then fails: mode, feedforward,
/// set-up and lockstep timeouts, both impairment specs and the real-time settings, and the fault
/// options (on_fault continue and fault injection need realtime). Throws ConfigError naming the
/// option (--mode, --impair-agents, --rt-priority, --on-fault, --kill-agent, ...) and the value.
void validate(const LaunchOptions& options);
/// Whether a run's phases share one set of processes (Launcher::run_phases_once): processes
/// "once" (refused with a ConfigError naming --processes unless the run is lockstep without
/// fault injection, a deployment or `has_hooks`), "per-phase" (never), "auto" (the default: when
/// it fits). Throws ConfigError on another value.
bool processes_once(const LaunchOptions& options, bool has_hooks);
/// The fault injection's joints against the robot's `num_joints`: throws ConfigError naming
/// --kill-agent / --restart-agent and the value when a joint is above it.
void validate_fault_joints(const LaunchOptions& options, int num_joints);
/// on_fault with kDefault resolved for options.mode.
OnFault on_fault_policy(const LaunchOptions& options) noexcept;

/// The node options of an agent on `domain`: the shared ones with the agents' impairment.
node::NodeOptions agent_node_options(const LaunchOptions& options, int domain);
/// The node options of the plant on `domain`: the shared ones, the plant's impairment, quiet.
node::NodeOptions plant_node_options(const LaunchOptions& options, int domain);
/// The node options of the designer on `domain`: domain, QoS file and profile only.
node::NodeOptions designer_node_options(const LaunchOptions& options, int domain);

/// `exe --joint J` + the agent's node options + agent_args + agent_args_for(J).
std::vector<std::string> agent_command(const std::filesystem::path& exe,
                                       const LaunchOptions& options, int domain, int joint);
/// `exe --robot R --gains G [--feedforward F]` + the designer's node options + designer_args.
std::vector<std::string> designer_command(const std::filesystem::path& exe,
                                          const LaunchOptions& options, int domain,
                                          const std::filesystem::path& gains);
/// `exe --mode M --duration S --robot R --trace P --require-gains --lockstep-timeout-ms T
/// [--ideal-sensors]` + the plant's node options + plant_args. `duration_s` in s.
std::vector<std::string> plant_command(const std::filesystem::path& exe,
                                       const LaunchOptions& options, int domain, double duration_s,
                                       const std::filesystem::path& trace);

}  // namespace jointnet::deploy
