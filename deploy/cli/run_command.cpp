// `jointnet run`: the product's main job. Runs an experiment on the distributed system: for each
// phase it starts the plant, n agents and the designer as separate OS processes (each in its own
// process group) that talk only over Fast DDS, publishes the agents' references, lets the plant
// run, collects its trace, and stops them. Then it writes summary.json, trace.csv, plots and
// report.md, prints a summary table, and exits non-zero if any process or any check failed.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "commands.hpp"
#include "jointnet/deploy/experiment.hpp"
#include "jointnet/deploy/process.hpp"
#include "jointnet/deploy/report.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/designer/weights.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/dds/shutdown.hpp"
#include "jointnet/dds/topics.hpp"
#include "jointnet/plant/errors.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/runtime/trace.hpp"

namespace jointnet::cli {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

struct RunArgs {
  std::string robot = default_robot_path();
  std::string mode = "realtime";
  std::string experiment = "paper";
  double feedforward = 0.0;
  bool ideal_sensors = false;
  std::string gains;
  std::string out = "jointnet-run";
  int domain = -1;
  double duration_s = 0.0;
  double amplitude_rad = deploy::kPaperAmplitudeRad;
  int rt_priority = 0;
  int lockstep_timeout_ms = 5000;
  int setup_timeout_s = 30;
  bool no_plots = false;
  bool quiet = false;
};

/// Thrown when the user pressed Ctrl-C (or the launcher got SIGTERM).
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted") {}
};

dds::ReferenceKind to_dds(agents::ReferenceKind k) {
  switch (k) {
    case agents::ReferenceKind::kStep: return dds::ReferenceKind::kStep;
    case agents::ReferenceKind::kSine: return dds::ReferenceKind::kSine;
    case agents::ReferenceKind::kCosine: return dds::ReferenceKind::kCosine;
    case agents::ReferenceKind::kHold: break;
  }
  return dds::ReferenceKind::kHold;
}

int pick_domain(int requested) {
  if (requested >= 0) return dds::resolve_domain(requested);
  if (std::getenv("JOINTNET_DOMAIN")) return dds::resolve_domain(std::nullopt);
  return 100 + static_cast<int>(::getpid() % 100);  // away from 0, and from other runs
}

/// The launcher's own participant: publishes each phase's references and watches the agents.
class Conductor {
 public:
  Conductor(int n, int domain, dds::Notifier& wake)
      : n_(n), wake_(wake), participant_({"jointnet-run", domain, "", dds::kDefaultParticipantProfile}) {
    for (int i = 1; i <= n; ++i) {
      const dds::JointTopic jt{static_cast<std::uint16_t>(i)};
      references_.push_back(std::make_unique<dds::Writer<dds::ReferenceTopic>>(participant_, jt));
      status_.push_back(std::make_unique<dds::Reader<dds::StatusTopic>>(participant_, jt, &wake_));
    }
  }

  /// Publishes the phase's references (version v) and waits until every agent reports it. Call
  /// it before the gains are published: an agent's status keeps only its latest note, so the
  /// "reference vN" note must be seen before the gains note replaces it.
  void publish_references(const deploy::Phase& phase, std::uint32_t version,
                          std::chrono::seconds timeout, const dds::ShutdownSignal& stop,
                          const std::vector<deploy::ChildProcess*>& watch) {
    for (int i = 0; i < n_; ++i) {
      if (!references_[static_cast<std::size_t>(i)]->wait_for_matched(1, timeout)) {
        throw std::runtime_error("agent " + std::to_string(i + 1) +
                                 " did not subscribe to its reference within " +
                                 std::to_string(timeout.count()) + " s");
      }
      const auto& r = phase.references[static_cast<std::size_t>(i)];
      dds::ReferenceSample s;
      s.joint_id = static_cast<std::uint16_t>(i + 1);
      s.version = version;
      s.kind = to_dds(r.kind);
      s.amplitude_rad = r.amplitude_rad;
      s.frequency_hz = r.frequency_hz;
      s.offset_rad = r.offset_rad;
      s.period_s = r.period_s;
      s.start_tick = r.start_tick;
      if (!references_[static_cast<std::size_t>(i)]->write(s)) {
        throw std::runtime_error("DDS refused the reference of joint " + std::to_string(i + 1));
      }
    }
    const std::string want = "reference v" + std::to_string(version);
    wait_all([&](const dds::StatusSample& st) { return st.message.rfind(want, 0) == 0; },
             "no " + want, timeout, stop, watch);
  }

  /// Drops every status received so far (from the agents of earlier phases, now stopped).
  void drain() {
    dds::Received<dds::StatusSample> st;
    for (auto& r : status_) {
      while (r->take(st)) {
      }
    }
  }

  /// Waits until every agent reports active gains.
  void wait_for_gains(std::chrono::seconds timeout, const dds::ShutdownSignal& stop,
                      const std::vector<deploy::ChildProcess*>& watch) {
    wait_all([](const dds::StatusSample& st) { return st.active_version > 0; }, "no active gains",
             timeout, stop, watch);
  }

 private:
  template <class Pred>
  void wait_all(Pred pred, const std::string& what, std::chrono::seconds timeout,
                const dds::ShutdownSignal& stop, const std::vector<deploy::ChildProcess*>& watch) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::vector<bool> ok(static_cast<std::size_t>(n_), false);
    dds::Received<dds::StatusSample> st;
    for (;;) {
      const auto seen = wake_.generation();
      for (int i = 0; i < n_; ++i) {
        while (status_[static_cast<std::size_t>(i)]->take(st)) {
          if (st.value.joint_id == i + 1 && pred(st.value)) ok[static_cast<std::size_t>(i)] = true;
        }
      }
      if (std::all_of(ok.begin(), ok.end(), [](bool b) { return b; })) return;
      if (stop.requested()) throw Interrupted();
      for (auto* c : watch) {
        if (auto rc = c->poll()) {
          throw std::runtime_error(c->name() + " exited (status " + std::to_string(*rc) +
                                   ") while the run was being set up; its log:\n" + c->log_tail());
        }
      }
      if (std::chrono::steady_clock::now() >= deadline) {
        std::string missing;
        for (int i = 0; i < n_; ++i) {
          if (!ok[static_cast<std::size_t>(i)]) missing += " joint " + std::to_string(i + 1);
        }
        throw std::runtime_error("the agents were not ready within " + std::to_string(timeout.count()) +
                                 " s (" + what + "):" + missing);
      }
      wake_.wait_until(seen, std::min(deadline, std::chrono::steady_clock::now() + 200ms));
    }
  }

  int n_;
  dds::Notifier& wake_;
  dds::Participant participant_;
  std::vector<std::unique_ptr<dds::Writer<dds::ReferenceTopic>>> references_;
  std::vector<std::unique_ptr<dds::Reader<dds::StatusTopic>>> status_;
};

std::vector<std::string> with_rt(const RunArgs& a, std::vector<std::string> argv) {
  if (a.rt_priority <= 0) return argv;
  std::vector<std::string> out{"/usr/bin/chrt", "-f", std::to_string(a.rt_priority)};
  out.insert(out.end(), argv.begin(), argv.end());
  return out;
}

int run(const RunArgs& a) {
  if (a.mode != "lockstep" && a.mode != "realtime") {
    throw plant::ConfigError("--mode '" + a.mode + "' must be lockstep or realtime");
  }
  if (!std::isfinite(a.feedforward)) throw plant::ConfigError("--feedforward must be finite");
  const auto model = plant::RobotModel::load(a.robot);
  const int n = model.num_joints();
  const double T = model.sample_period_s();
  const deploy::Experiment exp =
      a.experiment.size() > 5 && a.experiment.substr(a.experiment.size() - 5) == ".yaml"
          ? deploy::load_experiment(a.experiment, n, T)
          : deploy::make_experiment(a.experiment, n, T, a.duration_s, a.amplitude_rad);
  const fs::path out = a.out;
  fs::create_directories(out / "logs");
  fs::create_directories(out / "phases");

  // Gains: designed here once, before any DDS thread exists (CSDP runs in a forked child), or
  // validated from the user's file; every phase's designer process publishes this file.
  const fs::path gains_path = out / "gains.yaml";
  if (a.gains.empty()) {
    const auto weights = designer::load_design_weights(a.robot, n);
    const auto d = designer::design_gains(designer::augmented_model_for(model, weights),
                                          designer::Structure::kDecentralized);
    auto g = designer::gains_from_matrix(d.K);
    g.robot = model.name();
    g.period_s = T;
    g.h2_cost = d.analysis.h2_cost;
    designer::write_gains_yaml(gains_path, g);
    if (!a.quiet) std::cout << "designed decentralized gains (LMI-LQR on CSDP): " << gains_path.string() << "\n";
  } else {
    designer::write_gains_yaml(gains_path, designer::load_gains_yaml(a.gains, n));
  }

  const int domain = pick_domain(a.domain);
  const auto agent_bin = deploy::find_executable("jointnet-agent");
  const auto plant_bin = deploy::find_executable("jointnet-plant");
  const auto designer_bin = deploy::find_executable("jointnet-designer");

  dds::Notifier wake;
  dds::ShutdownSignal stop(wake);
  dds::clean_shm();
  Conductor conductor(n, domain, wake);
  if (!a.quiet) {
    std::cout << "experiment " << exp.name << ": " << exp.phases.size() << " phase(s), "
              << exp.duration_s() << " s of simulated time, mode " << a.mode << ", DDS domain "
              << domain << ", " << n << " agents + plant + designer per phase; output in "
              << out.string() << "\n";
  }

  std::vector<deploy::PhaseResult> results;
  int failures = 0;
  const auto run_start = std::chrono::steady_clock::now();
  for (std::size_t p = 0; p < exp.phases.size(); ++p) {
    const auto& ph = exp.phases[p];
    const std::string tag = std::to_string(p + 1) + "_" + ph.name;
    const fs::path trace_path = out / "phases" / (tag + ".trace.csv");
    const fs::path plant_json = out / "phases" / (tag + ".plant.json");
    std::vector<std::unique_ptr<deploy::ChildProcess>> procs;
    const std::string dom = std::to_string(domain);
    for (int i = 1; i <= n; ++i) {
      procs.push_back(std::make_unique<deploy::ChildProcess>(
          "agent " + std::to_string(i),
          with_rt(a, {agent_bin.string(), "--joint", std::to_string(i), "--domain", dom}),
          out / "logs" / (tag + ".agent" + std::to_string(i) + ".log")));
    }
    std::vector<deploy::ChildProcess*> watch;
    for (auto& c : procs) watch.push_back(c.get());
    if (!a.quiet) {
      std::cout << "phase " << p + 1 << "/" << exp.phases.size() << " " << ph.name << ": starting "
                << n + 1 << " processes ..." << std::flush;
    }
    const auto setup = std::chrono::seconds(a.setup_timeout_s);
    conductor.drain();
    conductor.publish_references(ph, static_cast<std::uint32_t>(p + 1), setup, stop, watch);
    std::vector<std::string> dargv{designer_bin.string(), "--robot", a.robot, "--gains",
                                   gains_path.string(), "--domain", dom};
    if (a.feedforward != 0.0) {
      std::ostringstream f;
      f.precision(17);
      f << a.feedforward;
      dargv.insert(dargv.end(), {"--feedforward", f.str()});
    }
    procs.push_back(std::make_unique<deploy::ChildProcess>("designer", dargv,
                                                           out / "logs" / (tag + ".designer.log")));
    watch.push_back(procs.back().get());
    conductor.wait_for_gains(setup, stop, watch);

    std::vector<std::string> pargv{plant_bin.string(), "--mode", a.mode, "--duration",
                                   std::to_string(ph.duration_s), "--robot", a.robot, "--domain", dom,
                                   "--trace", trace_path.string(), "--require-gains", "--quiet",
                                   "--lockstep-timeout-ms", std::to_string(a.lockstep_timeout_ms)};
    if (a.ideal_sensors) pargv.emplace_back("--ideal-sensors");
    deploy::ChildProcess plant_proc("plant", with_rt(a, pargv), out / "logs" / (tag + ".plant.log"), plant_json);
    if (!a.quiet) std::cout << " running" << std::flush;
    const auto t0 = std::chrono::steady_clock::now();
    int dots = 0;
    std::optional<int> rc;
    while (!(rc = plant_proc.wait_for(250ms))) {
      if (stop.requested()) {
        plant_proc.stop();
        for (auto& c : procs) c->stop();
        throw Interrupted();
      }
      for (auto& c : procs) {
        if (auto crc = c->poll(); crc && !rc) {
          plant_proc.stop();
          throw std::runtime_error(c->name() + " died during phase " + ph.name + " (status " +
                                   std::to_string(*crc) + "); its log:\n" + c->log_tail());
        }
      }
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!a.quiet && el > 1.0 * (dots + 1)) {
        std::cout << "." << std::flush;
        ++dots;
      }
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (auto& c : procs) {
      const int s = c->stop();
      if (s != 0 && s != 130 && s != 128 + SIGTERM) {
        std::cerr << "\n" << c->name() << " ended with status " << s << "; log:\n" << c->log_tail();
        ++failures;
      }
    }
    if (*rc != 0) {
      throw std::runtime_error("the plant failed in phase " + ph.name + " (exit " + std::to_string(*rc) +
                               "); its log:\n" + plant_proc.log_tail());
    }
    deploy::PhaseResult r;
    r.phase = &ph;
    r.trace = runtime::read_trace_csv(trace_path);
    std::ifstream pj(plant_json);
    try {
      pj >> r.plant_summary;
    } catch (const nlohmann::json::exception&) {
      r.plant_summary = nlohmann::json::object();
    }
    r.wall_s = r.plant_summary.contains("wall_s") ? r.plant_summary["wall_s"].get<double>() : wall;
    if (!a.quiet) {
      std::cout << " done (" << ph.duration_s << " s simulated, " << std::fixed;
      std::cout.precision(1);
      std::cout << wall << " s wall)\n";
      std::cout.unsetf(std::ios::fixed);
    }
    results.push_back(std::move(r));
  }
  dds::clean_shm();

  const Eigen::VectorXd vmax = model.voltage_limit();
  const auto summary = deploy::summarize(exp, results, a.mode,
                                         std::vector<double>(vmax.data(), vmax.data() + n));
  auto s = summary;
  s["launcher_wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
  s["domain"] = domain;
  s["feedforward"] = a.feedforward;
  s["ideal_sensors"] = a.ideal_sensors;
  s["process_failures"] = failures;
  {
    std::ofstream js(out / "summary.json");
    js << s.dump(1) << "\n";
  }
  deploy::write_merged_trace(out / "trace.csv", results);
  std::vector<std::string> plots;
  if (!a.no_plots) {
    const fs::path script = fs::path(JOINTNET_SOURCE_DIR) / "deploy" / "plot" / "plot_run.py";
    if (fs::exists("/usr/bin/python3") && fs::exists(script)) {
      const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + out.string() + "' > '" +
                              (out / "logs" / "plot.log").string() + "' 2>&1";
      if (std::system(cmd.c_str()) != 0) {
        std::cerr << "warning: plotting failed, see " << (out / "logs" / "plot.log").string() << "\n";
      }
      for (const auto& e : fs::directory_iterator(out)) {
        if (e.path().extension() == ".png") plots.push_back(e.path().filename().string());
      }
      std::sort(plots.begin(), plots.end());
    } else {
      std::cerr << "warning: no /usr/bin/python3 or " << script.string() << ": no plots\n";
    }
  }
  deploy::write_report_md(out, s, plots);
  deploy::print_summary_table(std::cout, s);
  std::cout << "\nwrote " << (out / "summary.json").string() << ", trace.csv, report.md"
            << (plots.empty() ? "" : " and " + std::to_string(plots.size()) + " plots") << "\n";
  const bool passed = s["checks"]["passed"].get<bool>() && failures == 0;
  if (!passed) std::cerr << "jointnet run: FAILED (see the checks above)\n";
  return passed ? 0 : 1;
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "run an experiment on the distributed system (plant, n agents, designer)");
  auto a = std::make_shared<RunArgs>();
  cmd->add_option("--robot", a->robot, "robot description (YAML naming its URDF)")->capture_default_str();
  cmd->add_option("--mode", a->mode, "realtime (1 kHz on CLOCK_MONOTONIC) or lockstep (deterministic)")->capture_default_str();
  cmd->add_option("--experiment", a->experiment, "paper, step, sine, or a custom experiment .yaml")->capture_default_str();
  cmd->add_option("--feedforward", a->feedforward, "feedforward factor f, u_ff = f Kpm r (the paper used 0.25)")->capture_default_str();
  cmd->add_flag("--ideal-sensors", a->ideal_sensors, "turn every sensor model off");
  cmd->add_option("--gains", a->gains, "a gains file to run instead of a fresh design");
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--domain", a->domain, "DDS domain id (default $JOINTNET_DOMAIN, else 100 + pid % 100)");
  cmd->add_option("--duration", a->duration_s, "length of each phase of a built-in experiment (s)");
  cmd->add_option("--amplitude", a->amplitude_rad, "step / sine amplitude of a built-in experiment (rad)")->capture_default_str();
  cmd->add_option("--rt-priority", a->rt_priority, "run plant and agents under chrt -f PRIORITY (root)");
  cmd->add_option("--lockstep-timeout-ms", a->lockstep_timeout_ms, "lockstep: fail if a tick's commands take longer")->capture_default_str();
  cmd->add_option("--setup-timeout", a->setup_timeout_s, "seconds allowed for discovery and set-up per phase")->capture_default_str();
  cmd->add_flag("--no-plots", a->no_plots, "skip the PNG plots");
  cmd->add_flag("--quiet", a->quiet, "print only the summary");
  cmd->callback([a] {
    int rc = 0;
    try {
      rc = run(*a);
    } catch (const Interrupted&) {
      dds::clean_shm();
      std::cerr << "\njointnet run: interrupted; every process was stopped\n";
      std::exit(130);
    }
    if (rc != 0) std::exit(rc);
  });
}

}  // namespace jointnet::cli
