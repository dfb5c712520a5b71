// The launcher (see launcher.hpp): each phase runs as separate OS processes over Fast DDS.
#include "jointnet/deploy/launcher/launcher.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/deploy/analysis/format.hpp"
#include "jointnet/deploy/launcher/conductor.hpp"
#include "jointnet/deploy/launcher/process.hpp"
#include "jointnet/error.hpp"
#include "jointnet/text.hpp"

namespace jointnet::deploy {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// True if `status` is ExitCode::kTeardownHung (deploy::stop_verdict), which it then warns of:
/// the process's work was done, only deleting its DDS entities hung.
bool warn_if_teardown_hung(int status, const Progress& progress, const std::string& name) {
  if (stop_verdict(status) != StopVerdict::kTeardownHung) return false;
  progress.warn(name +
                " ended with status 10: its work was done, but deleting its DDS entities "
                "hung (most likely Fast DDS 2.9's teardown deadlock, eProsima/Fast-DDS#6502; "
                "deploy/README.md, \"Exit codes\"); nothing the run collected is lost");
  return true;
}

/// True if the plant, whose run has ended, failed: any status but 0 and 10 (warned of).
bool plant_failed(int status, const Progress& progress, const std::string& name) {
  return status != 0 && !warn_if_teardown_hung(status, progress, name);
}

nlohmann::json read_json_or_empty(const fs::path& path) {
  std::ifstream in(path);
  try {
    nlohmann::json j;
    in >> j;
    return j;
  } catch (const nlohmann::json::exception&) {
    return nlohmann::json::object();
  }
}

/// SIGTERM to every process first, then each one's stop (SIGKILL after `grace`): they shut down
/// in parallel. Returns their exit statuses in order.
std::vector<int> stop_together(const std::vector<std::unique_ptr<ChildProcess>>& procs,
                               std::chrono::milliseconds grace = 3000ms) {
  for (const auto& c : procs) c->signal(SIGTERM);
  std::vector<int> status;
  for (const auto& c : procs) status.push_back(c->stop(grace));
  return status;
}

/// Stops `nodes` together and warns, with its log tail, of each one that ended otherwise than by
/// that stop, except those `ended` marks (a fault already recorded). Returns how many it warned
/// of.
int stop_and_count_failures(const std::vector<std::unique_ptr<ChildProcess>>& nodes,
                            std::chrono::milliseconds grace, const Progress& progress,
                            const std::vector<bool>& ended = {}) {
  const std::vector<int> status = stop_together(nodes, grace);
  int failures = 0;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (stop_verdict(status[i]) == StopVerdict::kClean || (i < ended.size() && ended[i])) continue;
    if (warn_if_teardown_hung(status[i], progress, nodes[i]->name())) continue;
    progress.warn(nodes[i]->name() + " ended with status " + std::to_string(status[i]) +
                  "; its log:\n" + nodes[i]->log_tail());
    ++failures;
  }
  return failures;
}

/// Throws jointnet::Error naming the first of `nodes` that has ended, `when` and its log tail.
void throw_if_any_ended(const std::vector<std::unique_ptr<ChildProcess>>& nodes,
                        const std::string& when) {
  for (const auto& c : nodes)
    if (const auto rc = c->poll())
      throw Error(ExitCode::kError, c->name() + " exited (status " + std::to_string(*rc) + ") " +
                                        when + "; its log:\n" + c->log_tail());
}

/// Where phase `spec` is: the simulated time every one of the n agents has answered (the oldest
/// newest tick of their status) against the phase's and the run's length.
ProgressState phase_progress(const PhaseSpec& spec, const dds::StatusBoard& board, int n,
                             double wall_s) {
  std::uint64_t tick = ~std::uint64_t{0};
  for (int j = 1; j <= n; ++j)
    tick = std::min(tick, board.has(j) ? board.at(j).last_tick : std::uint64_t{0});
  const double done = static_cast<double>(tick) * spec.period_s;
  const double total = spec.run_total_s > 0.0 ? spec.run_total_s : spec.duration_s;
  return {spec.index + 1,         spec.count, spec.name, done, spec.duration_s,
          spec.run_done_s + done, total,      wall_s};
}

/// The JSON objects among the lines of `path` written so far (a plant's summary lines).
std::vector<nlohmann::json> json_lines(const fs::path& path) {
  std::vector<nlohmann::json> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line.front() != '{') continue;
    try {
      out.push_back(nlohmann::json::parse(line));
    } catch (const nlohmann::json::exception&) {
      break;  // a line still being written
    }
  }
  return out;
}

/// `now`'s counters of refused samples minus `before`'s (the phase's share of a persistent
/// agent's counts), the rest of `now` as it is.
dds::StatusSample phase_counts(dds::StatusSample now, const dds::StatusSample& before) {
  const auto minus = [](std::uint64_t& a, std::uint64_t b) { a = a >= b ? a - b : 0; };
  minus(now.foreign_samples_dropped, before.foreign_samples_dropped);
  minus(now.stale_samples_dropped, before.stale_samples_dropped);
  minus(now.malformed_states_refused, before.malformed_states_refused);
  minus(now.far_tick_states_refused, before.far_tick_states_refused);
  minus(now.session_states_refused, before.session_states_refused);
  minus(now.tick_resyncs, before.tick_resyncs);
  minus(now.gains_rejected, before.gains_rejected);
  minus(now.stale_gains_refused, before.stale_gains_refused);
  minus(now.commits_ignored, before.commits_ignored);
  minus(now.references_rejected, before.references_rejected);
  return now;
}

}  // namespace

int pick_domain(std::optional<int> requested) {
  if (requested || std::getenv("JOINTNET_DOMAIN")) return dds::resolve_domain(requested);
  return 100 + static_cast<int>(::getpid() % 100);  // away from 0, and from other runs
}

/// The processes of one phase; its destructor stops whatever still runs (the plant first).
class Launcher::Phase {
 public:
  Phase(Launcher& l, const PhaseSpec& spec)
      : l_(l),
        spec_(spec),
        trace_(l.out_ / "phases" / (spec.tag() + ".trace.csv")),
        plant_json_(l.out_ / "phases" / (spec.tag() + ".plant.json")) {}
  ~Phase() {
    if (plant_) plant_->stop(grace());
    stop_together(nodes_, grace());
  }
  Phase(const Phase&) = delete;
  Phase& operator=(const Phase&) = delete;

  /// Starts the agents, publishes the references, starts the designer and waits until every
  /// agent runs the phase's reference and gains (typed fields: the order does not matter).
  void set_up() {
    Conductor& c = *l_.conductor_;
    c.reset();
    for (int j = 1; j <= l_.n_; ++j)
      start("agent " + std::to_string(j), agent_command(l_.agent_exe_, l_.options_, l_.domain_, j),
            "agent" + std::to_string(j));
    const auto setup = std::chrono::seconds(l_.options_.setup_timeout_s);
    const auto version = static_cast<std::uint32_t>(spec_.index + 1);
    const WaitGuard guard = [this] { check_nodes("while the run was being set up"); };
    c.publish_references(spec_.references, version, setup, guard);
    start("designer", designer_command(l_.designer_exe_, l_.options_, l_.domain_, l_.gains_),
          "designer");
    c.wait_for_all([version](const dds::StatusSample& s) { return agent_ready(s, version); },
                   "reference v" + std::to_string(version) + " and active gains", setup, guard);
  }

  std::chrono::milliseconds grace() const {
    return std::chrono::milliseconds(l_.options_.stop_grace_ms);
  }

  void start_plant() {
    plant_ = std::make_unique<ChildProcess>(
        "plant", plant_command(l_.plant_exe_, l_.options_, l_.domain_, spec_.duration_s, trace_),
        log_path("plant"), plant_json_);
    t0_ = Clock::now();
  }

  /// Waits for the plant, watching Ctrl-C and the other nodes, calling while_running, injecting
  /// the faults asked for and updating the progress line twice a second. Returns the plant's exit
  /// status.
  int supervise(const PhaseHooks& hooks, PhaseContext& ctx) {
    const LaunchOptions& o = l_.options_;
    const bool injecting = !o.kill_agents.empty() || !o.restart_agents.empty();
    const auto poll = hooks.while_running || injecting ? 50ms : 250ms;
    int updates = 0;
    std::optional<int> rc;
    while (!(rc = plant_->wait_for(poll))) {
      l_.interruption_.check();
      const double elapsed = seconds_since(t0_);
      watch_nodes(elapsed);
      if (injecting) inject_faults(elapsed);
      l_.conductor_->poll();
      if (hooks.while_running) {
        ctx.elapsed_s = elapsed;
        hooks.while_running(ctx);
      }
      if (elapsed > 0.5 * (updates + 1)) {
        l_.progress_.status(progress_line(progress_state(elapsed)), 20);  // logs: every 10 s
        ++updates;
      }
    }
    wall_s_ = seconds_since(t0_);
    return *rc;
  }

  ProgressState progress_state(double wall_s) const {
    return phase_progress(spec_, l_.conductor_->board(), l_.n_, wall_s);
  }

  /// Stops the agents and the designer, collects their last status, the trace and the plant's
  /// summary. Throws if the plant failed.
  PhaseRun finish(int plant_status) {
    PhaseRun r;
    r.process_failures = stop_and_count_failures(nodes_, grace(), l_.progress_, ended_);
    l_.conductor_->wait_quietly(agent_stopped, 2000ms);  // their last status, typed
    if (plant_failed(plant_status, l_.progress_, plant_->name()))
      throw Error(ExitCode::kError, "the plant failed in phase " + spec_.name + " (exit " +
                                        std::to_string(plant_status) + "); its log:\n" +
                                        plant_->log_tail());
    r.trace = read_trace_csv(trace_);
    r.plant_summary = read_json_or_empty(plant_json_);
    r.wall_s =
        r.plant_summary.contains("wall_s") ? r.plant_summary["wall_s"].get<double>() : wall_s_;
    for (int j = 1; j <= l_.n_; ++j) r.agent_status.push_back(l_.conductor_->board().at(j));
    r.designer_versions = l_.conductor_->designer_versions();
    r.faults = faults_;
    l_.progress_.end_status("phase " + std::to_string(spec_.index + 1) + "/" +
                            std::to_string(spec_.count) + " " + spec_.name + ":");
    l_.progress_.line(" done (" + format_number(spec_.duration_s, 6) + " s simulated, " +
                      format_fixed(wall_s_, 1) + " s wall)");
    return r;
  }

 private:
  fs::path log_path(const std::string& node) const {
    return l_.out_ / "logs" / (spec_.tag() + "." + node + ".log");
  }
  void start(const std::string& name, const std::vector<std::string>& argv,
             const std::string& log) {
    nodes_.push_back(std::make_unique<ChildProcess>(name, argv, log_path(log)));
    ended_.push_back(false);
  }
  /// While the plant runs: a node that ended is a fault. An agent's is recorded and the phase
  /// runs on under on_fault continue (the plant's drive watchdog holds its joint safe); the
  /// designer's, or any under on_fault stop, throws as check_nodes does.
  void watch_nodes(double elapsed) {
    const bool go_on = on_fault_policy(l_.options_) == OnFault::kContinue;
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      if (ended_[i]) continue;
      const std::optional<int> rc = nodes_[i]->poll();
      if (!rc) continue;
      const int joint = static_cast<int>(i) + 1;
      if (!go_on || joint > l_.n_)
        throw Error(ExitCode::kError, nodes_[i]->name() + " exited (status " + std::to_string(*rc) +
                                          ") during phase " + spec_.name + "; its log:\n" +
                                          nodes_[i]->log_tail());
      ended_[i] = true;
      AgentFault f{joint, elapsed, *rc, killed(joint), -1.0, {}};
      f.what = nodes_[i]->name() + " exited (status " + std::to_string(*rc) +
               (f.injected ? ", killed by --kill-agent" : "") + ") " + format_fixed(elapsed, 2) +
               " s after the plant started";
      l_.progress_.warn(f.what + "; --on-fault continue: the run goes on, joint " +
                        std::to_string(joint) + "'s drive holds its safe law; its log:\n" +
                        nodes_[i]->log_tail(5));
      faults_.push_back(std::move(f));
    }
  }
  /// True if --kill-agent has killed agent `joint` in this phase.
  bool killed(int joint) const {
    return std::find(killed_joints_.begin(), killed_joints_.end(), joint) != killed_joints_.end();
  }
  /// --kill-agent J@S and --restart-agent J@S whose time has come, each once per phase.
  void inject_faults(double elapsed) {
    const LaunchOptions& o = l_.options_;
    kills_done_.resize(o.kill_agents.size(), false);
    restarts_done_.resize(o.restart_agents.size(), false);
    for (std::size_t e = 0; e < o.kill_agents.size(); ++e) {
      if (kills_done_[e] || elapsed < o.kill_agents[e].at_s) continue;
      kills_done_[e] = true;
      const int joint = o.kill_agents[e].joint;
      if (ended_[static_cast<std::size_t>(joint - 1)]) continue;
      killed_joints_.push_back(joint);
      nodes_[static_cast<std::size_t>(joint - 1)]->signal(SIGKILL);
      l_.progress_.print(" [kill -9 agent " + std::to_string(joint) + "]");
    }
    for (std::size_t e = 0; e < o.restart_agents.size(); ++e) {
      if (restarts_done_[e] || elapsed < o.restart_agents[e].at_s) continue;
      restarts_done_[e] = true;
      restart_agent(o.restart_agents[e].joint, elapsed);
    }
  }
  /// A fresh agent of `joint` in place of the one that ended (its log: <tag>.agentJ.restart.log).
  void restart_agent(int joint, double elapsed) {
    const auto i = static_cast<std::size_t>(joint - 1);
    if (!ended_[i] && nodes_[i]->wait_for(1000ms)) watch_nodes(elapsed);  // a kill just sent
    if (!ended_[i]) {
      l_.progress_.warn("--restart-agent " + std::to_string(joint) + ": agent " +
                        std::to_string(joint) + " still runs, not restarted");
      return;
    }
    nodes_[i] =
        std::make_unique<ChildProcess>("agent " + std::to_string(joint),
                                       agent_command(l_.agent_exe_, l_.options_, l_.domain_, joint),
                                       log_path("agent" + std::to_string(joint) + ".restart"));
    ended_[i] = false;
    for (auto f = faults_.rbegin(); f != faults_.rend(); ++f)
      if (f->joint == joint) {
        f->restarted_at_s = elapsed;
        break;
      }
    l_.progress_.print(" [agent " + std::to_string(joint) + " restarted]");
  }
  /// Throws Interrupted on Ctrl-C, std::runtime_error if an agent or the designer has ended.
  void check_nodes(const std::string& when) {
    l_.interruption_.check();
    throw_if_any_ended(nodes_, when);
  }

  Launcher& l_;
  const PhaseSpec& spec_;
  fs::path trace_, plant_json_;
  std::vector<std::unique_ptr<ChildProcess>> nodes_;  ///< agents, then the designer
  std::vector<bool> ended_;  ///< per node: ended while the plant ran (a fault recorded)
  std::vector<AgentFault> faults_;
  std::vector<bool> kills_done_, restarts_done_;  ///< per --kill-agent / --restart-agent
  std::vector<int> killed_joints_;                ///< the joints --kill-agent killed
  std::unique_ptr<ChildProcess> plant_;
  Clock::time_point t0_;
  double wall_s_ = 0.0;
};

Launcher::Launcher(const LaunchOptions& options, int num_joints, fs::path out, fs::path gains,
                   Interruption& interruption)
    : options_(options),
      n_(num_joints),
      out_(std::move(out)),
      gains_(std::move(gains)),
      interruption_(interruption),
      domain_claim_(options.nodes.domain),
      domain_(domain_claim_.domain()),
      agent_exe_(find_executable("jointnet-agent")),
      plant_exe_(find_executable("jointnet-plant")),
      designer_exe_(find_executable("jointnet-designer")),
      progress_(options.quiet) {
  validate_fault_joints(options_, n_);
  if (domain_claim_.moved()) progress_.warn(domain_claim_.describe());
  fs::create_directories(out_ / "logs");
  fs::create_directories(out_ / "phases");
  dds::clean_shm();
  node::NodeOptions own = designer_node_options(options_, domain_);
  own.qos_variant = options_.nodes.qos_variant;
  conductor_ =
      std::make_unique<Conductor>(own.participant("jointnet-run"), n_, interruption_.wake());
}

Launcher::~Launcher() {
  conductor_.reset();
  dds::clean_shm();
}

/// Every phase of a lockstep run with one set of processes (--processes once): n agents and
/// the designer started once, and one plant process that runs the phases as sessions
/// (jointnet-plant --phase-durations). For each phase the conductor publishes the references
/// (version = the phase's number), waits until every agent runs them, and the plant, which
/// waits for the same, runs the phase from home and prints its summary line; the phase's trace
/// and summary are then filed as run_phase files them. Its destructor stops what still runs.
class Launcher::Persistent {
 public:
  Persistent(Launcher& l, const std::vector<PhaseSpec>& specs)
      : l_(l),
        specs_(specs),
        plant_json_(l.out_ / "phases" / "plant.json"),
        trace_pattern_(l.out_ / "phases" / "phase{phase}.trace.csv") {}
  ~Persistent() {
    if (plant_) plant_->stop(grace());
    stop_together(nodes_, grace());
  }
  Persistent(const Persistent&) = delete;
  Persistent& operator=(const Persistent&) = delete;

  std::vector<PhaseRun> run() {
    Conductor& c = *l_.conductor_;
    c.reset();
    const WaitGuard guard = [this] { check_nodes(); };
    std::vector<PhaseRun> runs;
    std::vector<dds::StatusSample> before(static_cast<std::size_t>(l_.n_));
    for (const PhaseSpec& spec : specs_) {
      l_.progress_.print("phase " + std::to_string(spec.index + 1) + "/" +
                         std::to_string(spec.count) + " " + spec.name + ": ");
      if (spec.index == 0) {  // all at once: each waits for what it needs (typed statuses)
        l_.progress_.print("starting " + std::to_string(l_.n_ + 2) +
                           " processes for every phase ...");
        for (int j = 1; j <= l_.n_; ++j)
          start("agent " + std::to_string(j),
                agent_command(l_.agent_exe_, l_.options_, l_.domain_, j),
                "agent" + std::to_string(j));
        start("designer", designer_command(l_.designer_exe_, l_.options_, l_.domain_, l_.gains_),
              "designer");
        start_plant();  // it waits until every agent runs the phase's reference and gains
        l_.mark("processes started");
      }
      const auto setup = std::chrono::seconds(l_.options_.setup_timeout_s);
      const auto version = static_cast<std::uint32_t>(spec.index + 1);
      c.publish_references(spec.references, version, setup, guard);
      c.wait_for_all([version](const dds::StatusSample& s) { return agent_ready(s, version); },
                     "reference v" + std::to_string(version) + " and active gains", setup, guard);
      const std::string phase = "phase " + std::to_string(spec.index + 1);
      l_.mark(phase + " ready");
      l_.progress_.print(" running");
      const auto t0 = Clock::now();
      if (!runs.empty()) read_trace(runs.back(), spec.index);  // the phase before's, meanwhile
      const nlohmann::json summary = wait_for_phase(spec, t0);
      l_.mark(phase + " summary");
      PhaseRun r;
      const fs::path trace = l_.out_ / "phases" / (spec.tag() + ".trace.csv");
      fs::rename(l_.out_ / "phases" / ("phase" + std::to_string(spec.index + 1) + ".trace.csv"),
                 trace);
      std::ofstream(l_.out_ / "phases" / (spec.tag() + ".plant.json")) << summary.dump() << "\n";
      traces_.push_back(trace);  // read while the next phase runs: it is not needed before
      r.plant_summary = summary;
      r.wall_s = summary.contains("wall_s") ? summary["wall_s"].get<double>() : seconds_since(t0);
      if (spec.index + 1 == specs_.size()) {
        r.process_failures = finish();
        l_.mark("processes stopped");
      }
      for (int j = 1; j <= l_.n_; ++j) {
        const auto i = static_cast<std::size_t>(j - 1);
        const dds::StatusSample now = c.board().at(j);
        r.agent_status.push_back(phase_counts(now, before[i]));
        before[i] = now;
      }
      r.designer_versions = c.designer_versions();
      l_.progress_.end_status("phase " + std::to_string(spec.index + 1) + "/" +
                              std::to_string(spec.count) + " " + spec.name + ":");
      l_.progress_.line(" done (" + format_number(spec.duration_s, 6) + " s simulated, " +
                        format_fixed(seconds_since(t0), 1) + " s wall)");
      runs.push_back(std::move(r));
    }
    read_trace(runs.back(), runs.size());
    return runs;
  }

 private:
  /// Reads the trace of phase `number` (1-based) into `run`.
  void read_trace(PhaseRun& run, std::size_t number) {
    run.trace = read_trace_csv(traces_.at(number - 1));
    l_.mark("phase " + std::to_string(number) + " trace read");
  }
  std::chrono::milliseconds grace() const {
    return std::chrono::milliseconds(l_.options_.stop_grace_ms);
  }
  void start(const std::string& name, const std::vector<std::string>& argv,
             const std::string& log) {
    nodes_.push_back(
        std::make_unique<ChildProcess>(name, argv, l_.out_ / "logs" / ("run." + log + ".log")));
  }
  void start_plant() {
    std::vector<std::string> argv = plant_command(l_.plant_exe_, l_.options_, l_.domain_,
                                                  specs_.front().duration_s, trace_pattern_);
    std::string durations;
    for (const PhaseSpec& s : specs_)
      durations += (durations.empty() ? "" : ",") + exact_number(s.duration_s);
    // Each phase's wait for the agents is bounded by the launcher's own set-up timeout.
    argv.insert(argv.end(), {"--phase-durations", durations, "--discovery-timeout-ms",
                             std::to_string(std::int64_t{l_.options_.setup_timeout_s} * 1000)});
    std::filesystem::remove(plant_json_);  // an earlier run's lines are not this run's phases
    plant_ = std::make_unique<ChildProcess>("plant", argv, l_.out_ / "logs" / "run.plant.log",
                                            plant_json_);
  }
  /// Waits until the plant printed phase `spec`'s summary line, watching Ctrl-C, the plant and
  /// the other nodes, and updating the progress line. Throws if the plant ends first or reports
  /// a failed phase.
  nlohmann::json wait_for_phase(const PhaseSpec& spec, Clock::time_point t0) {
    int updates = 0;
    for (bool plant_ended = false;;) {
      const std::vector<nlohmann::json> lines = json_lines(plant_json_);
      if (lines.size() > spec.index) {
        const nlohmann::json& j = lines[spec.index];
        if (j.value("exit_code", 0) != 0)
          throw Error(ExitCode::kError, "the plant failed in phase " + spec.name + " (exit " +
                                            std::to_string(j.value("exit_code", 0)) +
                                            "); its log:\n" + plant_->log_tail());
        return j;
      }
      if (plant_ended)  // and its lines, read after it ended, do not have this phase's
        throw Error(ExitCode::kError,
                    "the plant ended (exit " + std::to_string(plant_->poll().value_or(-1)) +
                        ") in phase " + spec.name + "; its log:\n" + plant_->log_tail());
      // After the last phase the plant prints its summary line and exits at once: read its
      // lines once more after it ended.
      if (plant_->wait_for(20ms)) {
        plant_ended = true;
        continue;
      }
      check_nodes();
      l_.conductor_->poll();
      const double elapsed = seconds_since(t0);
      if (elapsed > 0.5 * (updates + 1)) {
        l_.progress_.status(progress_line(progress_state(spec, elapsed)), 20);
        ++updates;
      }
    }
  }
  ProgressState progress_state(const PhaseSpec& spec, double wall_s) const {
    return phase_progress(spec, l_.conductor_->board(), l_.n_, wall_s);
  }
  /// After the last phase: the plant's exit, then the agents' and the designer's stop. Returns
  /// the nodes that ended with an unexpected status.
  int finish() {
    plant_->signal(SIGTERM);  // the plant and the other nodes shut down in parallel
    const int failures = stop_and_count_failures(nodes_, grace(), l_.progress_);
    const int plant_status = plant_->stop(grace());
    if (plant_failed(plant_status, l_.progress_, plant_->name()))
      throw Error(ExitCode::kError, "the plant ended with status " + std::to_string(plant_status) +
                                        "; its log:\n" + plant_->log_tail());
    l_.conductor_->wait_quietly(agent_stopped, 2000ms);  // their last status, typed
    return failures;
  }
  /// Throws Interrupted on Ctrl-C, jointnet::Error if an agent, the designer or the plant has
  /// ended.
  void check_nodes() {
    l_.interruption_.check();
    if (plant_)
      if (const auto rc = plant_->poll())
        throw Error(ExitCode::kError, "the plant ended (exit " + std::to_string(*rc) +
                                          ") before its phase; its log:\n" + plant_->log_tail());
    throw_if_any_ended(nodes_, "during the run");
  }

  Launcher& l_;
  const std::vector<PhaseSpec>& specs_;
  fs::path plant_json_, trace_pattern_;
  std::vector<fs::path> traces_;                      ///< each finished phase's trace file
  std::vector<std::unique_ptr<ChildProcess>> nodes_;  ///< agents, then the designer
  std::unique_ptr<ChildProcess> plant_;
};

std::vector<PhaseRun> Launcher::run_phases_once(const std::vector<PhaseSpec>& phases) {
  if (phases.empty()) return {};
  Persistent run(*this, phases);
  return run.run();
}

PhaseRun Launcher::run_phase(const PhaseSpec& spec, const PhaseHooks& hooks) {
  progress_.print("phase " + std::to_string(spec.index + 1) + "/" + std::to_string(spec.count) +
                  " " + spec.name + ": starting " + std::to_string(n_ + 2) + " processes ...");
  const std::string name = "phase " + std::to_string(spec.index + 1);
  Phase phase(*this, spec);
  PhaseContext ctx{spec, n_, domain_, conductor_->participant(), conductor_->board()};
  phase.set_up();
  mark(name + " ready");
  if (hooks.before_plant) hooks.before_plant(ctx);
  phase.start_plant();
  progress_.print(" running");
  const int plant_status = phase.supervise(hooks, ctx);
  mark(name + " plant ended");
  PhaseRun run = phase.finish(plant_status);
  mark(name + " processes stopped");
  return run;
}

}  // namespace jointnet::deploy
