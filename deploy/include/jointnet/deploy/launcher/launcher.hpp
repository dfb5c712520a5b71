#pragma once
/// The launcher: runs the phases of an experiment on the distributed system. For each phase it
/// starts n agents, the designer and the plant as separate OS processes (each in its own process
/// group, its log in logs/) that talk only over Fast DDS, publishes the agents' references, waits
/// until every agent runs that reference and gains, lets the plant run, stops every process and
/// returns the plant's trace and summary. What a phase means (windows, figures, reports) is the
/// experiments' business (jointnet/deploy/experiments/), not the launcher's.
///
/// Not real-time code: this is the conductor, off every control path.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "jointnet/agents/reference.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/samples.hpp"
#include "jointnet/dds/status_board.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/deploy/launcher/domain.hpp"
#include "jointnet/deploy/launcher/interruption.hpp"
#include "jointnet/deploy/launcher/node_commands.hpp"
#include "jointnet/deploy/launcher/progress.hpp"
#include "jointnet/deploy/launcher/timeline.hpp"

namespace jointnet::deploy {

class Conductor;

/// Picks a run's domain id: `requested` if set, else $JOINTNET_DOMAIN if set, else
/// 100 + pid % 100 (away from 0 and from other runs). Throws ConfigError on a bad value.
int pick_domain(std::optional<int> requested);

/// One phase as the launcher runs it.
struct PhaseSpec {
  std::string name;         ///< e.g. "step_j1"; its files are <index + 1>_<name>.*
  std::size_t index = 0;    ///< 0-based position in the run
  std::size_t count = 1;    ///< phases in the run (for the progress line)
  double duration_s = 0.0;  ///< the plant's --duration (s of simulated time)
  std::vector<agents::ReferenceSpec> references;  ///< one per joint (index 0 = joint 1)
  // For the progress line only:
  double period_s = 0.001;   ///< the plant's sample period T
  double run_done_s = 0.0;   ///< simulated seconds of the phases before this one
  double run_total_s = 0.0;  ///< simulated seconds of the whole run (0: this phase's)

  /// "<index + 1>_<name>", the stem of the phase's logs and outputs.
  std::string tag() const { return std::to_string(index + 1) + "_" + name; }
};

/// What a hook sees of the running phase.
struct PhaseContext {
  const PhaseSpec& phase;
  int n;                          ///< number of joints
  int domain;                     ///< the run's DDS domain id
  dds::Participant& participant;  ///< the launcher's own participant (create readers/writers on it)
  const dds::StatusBoard& agents;  ///< the latest status of every agent
  double elapsed_s = 0.0;          ///< while_running: wall time since the plant process started (s)
};

/// Extension points of a phase (both may be empty).
struct PhaseHooks {
  /// Called once every agent runs its reference and gains, before the plant starts.
  std::function<void(PhaseContext&)> before_plant;
  /// Called about every 50 ms while the plant runs.
  std::function<void(PhaseContext&)> while_running;
};

/// An agent that ended while its phase's plant ran, with on_fault continue (issue 12): its joint
/// lost its controller, the plant's drive watchdog held it in its safe law.
struct AgentFault {
  int joint = 0;          ///< 1..n
  double at_s = 0.0;      ///< when the launcher saw it end: wall s after the plant process started
  int status = 0;         ///< its exit status (137: killed by SIGKILL)
  bool injected = false;  ///< killed by --kill-agent
  /// When a fresh agent of the joint was started (--restart-agent), wall s as at_s; < 0: never.
  double restarted_at_s = -1.0;
  std::string what;  ///< e.g. "agent 2 exited (status 137, killed by --kill-agent 2@4)"
};

/// What a phase produced.
struct PhaseRun {
  Trace trace;                   ///< the plant's trace (phases/<tag>.trace.csv)
  nlohmann::json plant_summary;  ///< the plant's JSON summary (phases/<tag>.plant.json; {} if none)
  double wall_s = 0.0;           ///< the plant's wall_s, else the launcher's measure (s)
  int process_failures = 0;      ///< agents and designer that ended with an unexpected status
  /// The last status of every agent (index joint − 1), its final one when it arrived in time
  /// (health kStopping: the counts of the whole phase); a default sample if none arrived.
  std::vector<dds::StatusSample> agent_status;
  /// Every gains version the phase's designer said it published (DesignerStatus), ascending;
  /// empty if it never said.
  std::vector<std::uint32_t> designer_versions;
  /// The agents that ended while the plant ran (on_fault continue), in the order seen; their
  /// end is not a process failure.
  std::vector<AgentFault> faults;
};

class Launcher {
 public:
  /// Finds the node executables (find_executable), picks the domain and creates the launcher's
  /// participant on it (options.nodes' QoS file and profile). `out` gets logs/ and phases/;
  /// `gains` is the file every phase's designer publishes. Call validate(options) first. Throws
  /// jointnet::Error if an executable is missing, as dds::Participant does otherwise.
  Launcher(const LaunchOptions& options, int num_joints, std::filesystem::path out,
           std::filesystem::path gains, Interruption& interruption);
  ~Launcher();  ///< removes the run's Fast DDS shared-memory files
  Launcher(const Launcher&) = delete;
  Launcher& operator=(const Launcher&) = delete;

  int domain() const noexcept { return domain_; }

  /// Marks the run's stages (processes started, each phase ready / running / done, stopped) on
  /// `timeline` from now on (nullptr: none). The timeline must outlive the launcher's runs.
  void set_timeline(Timeline* timeline) noexcept { timeline_ = timeline; }

  /// Runs one phase with fresh processes. Throws Interrupted on Ctrl-C, TimeoutError when set-up
  /// times out, jointnet::Error when a node exits early or the plant fails (with the node's
  /// log tail); every process of the phase has been stopped when it throws. With on_fault
  /// continue, an agent that ends while the plant runs is recorded in PhaseRun::faults instead
  /// (the designer ending still throws); the fault injection (kill_agents, restart_agents) runs
  /// while the plant does.
  PhaseRun run_phase(const PhaseSpec& phase, const PhaseHooks& hooks = {});

  /// Runs every phase of a lockstep run with one set of processes (issue 14, target 5): n
  /// agents and the designer once, one plant that runs the phases as sessions from home (a new
  /// session id each; jointnet-plant --phase-durations). Per phase: the references (version =
  /// phase number), the wait until every agent runs them, the plant's phase; its trace and
  /// summary are filed as run_phase files them (phases/<tag>.*). Logs: logs/run.<node>.log.
  /// agent_status: the counters of refused samples are the phase's share (each agent's counts
  /// at the phase's end minus those at the previous one's). Throws as run_phase; call only when
  /// processes_once() says so.
  std::vector<PhaseRun> run_phases_once(const std::vector<PhaseSpec>& phases);

 private:
  class Phase;
  class Persistent;
  LaunchOptions options_;
  int n_;
  std::filesystem::path out_;
  std::filesystem::path gains_;
  Interruption& interruption_;
  DomainClaim domain_claim_;  ///< the run's domain, claimed on this host while the run lasts
  int domain_;
  std::filesystem::path agent_exe_, plant_exe_, designer_exe_;
  std::unique_ptr<Conductor> conductor_;
  Progress progress_;
  Timeline* timeline_ = nullptr;
  void mark(const std::string& what) {
    if (timeline_) timeline_->mark(what);
  }
};

}  // namespace jointnet::deploy
