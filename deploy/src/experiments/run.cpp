// `jointnet run` (see run.hpp): the experiment's phases through the launcher, then its outputs.
#include "jointnet/deploy/experiments/run.hpp"

#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "jointnet/deploy/launcher/plot.hpp"
#include "jointnet/deploy/launcher/progress.hpp"
#include "jointnet/designer/analysis.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/error.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/text.hpp"

namespace jointnet::deploy {
namespace {

namespace fs = std::filesystem;

/// "LMI-LQR on CSDP" for the paper's design, else the choice ("structured-h2, ...").
std::string design_text(const designer::DesignChoice& d) {
  return d.is_default() ? std::string("LMI-LQR on CSDP") : d.describe();
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() > tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

PhaseSpec phase_spec(const Experiment& e, std::size_t index) {
  const Phase& p = e.phases[index];
  double before = 0.0;
  for (std::size_t i = 0; i < index; ++i) before += e.phases[i].duration_s;
  return {p.name,       index,      e.phases.size(), p.duration_s,
          p.references, e.period_s, before,          e.duration_s()};
}

/// What the phases produced.
struct Phases {
  std::vector<PhaseResult> results;
  int domain = 0;
  int failures = 0;   ///< nodes that ended with an unexpected status
  bool once = false;  ///< one set of processes for every phase (Launcher::run_phases_once)
};

/// Every phase of `exp` through one launcher (its participant and shared-memory files are gone
/// when this returns).
Phases run_phases(const RunOptions& o, const LaunchOptions& launch, const Experiment& exp, int n,
                  const fs::path& gains, Interruption& stop, Timeline& timeline) {
  const bool once = processes_once(launch, o.hooks.before_plant || o.hooks.while_running);
  Launcher launcher(launch, n, o.out, gains, stop);
  timeline.mark("launcher ready");
  launcher.set_timeline(&timeline);
  Progress(o.quiet).line("experiment " + exp.name + ": " + std::to_string(exp.phases.size()) +
                         " phase(s), " + format_number(exp.duration_s(), 6) +
                         " s of simulated time, mode " + launch.mode + ", DDS domain " +
                         std::to_string(launcher.domain()) + ", " + std::to_string(n) +
                         " agents + plant + designer " +
                         (once ? "for every phase (a plant session per phase)" : "per phase") +
                         "; output in " + o.out.string());
  Phases out;
  out.domain = launcher.domain();
  out.once = once;
  std::vector<PhaseRun> runs;
  if (once) {
    std::vector<PhaseSpec> specs;
    for (std::size_t p = 0; p < exp.phases.size(); ++p) specs.push_back(phase_spec(exp, p));
    runs = launcher.run_phases_once(specs);
  }
  for (std::size_t p = 0; p < exp.phases.size(); ++p) {
    PhaseRun run = once ? std::move(runs[p]) : launcher.run_phase(phase_spec(exp, p), o.hooks);
    out.failures += run.process_failures;
    out.results.push_back({&exp.phases[p], std::move(run.trace), std::move(run.plant_summary),
                           run.wall_s, std::move(run.agent_status),
                           std::move(run.designer_versions), std::move(run.faults)});
  }
  return out;
}

/// The warning for step windows too short for the gains' designed settling times (empty: none,
/// or the gains have no settling time on the linear model, e.g. an unstable set: the run's own
/// checks report that).
std::string short_step_window_warning(const RunOptions& o, const Experiment& exp,
                                      const plant::RobotModel& model,
                                      const designer::GainSet& gains) {
  std::vector<double> settling;
  try {
    designer::DesignWeights w = designer::load_design_weights(o.launch.robot, model.num_joints());
    w.integrator = gains.integrator_on == "link_position" ? designer::IntegratorOn::kLinkPosition
                                                          : designer::IntegratorOn::kMotorPosition;
    const Eigen::VectorXd ts = designer::step_settling_time_s(
        designer::augmented_model_for(model, w), designer::gains_to_matrix(gains));
    settling.assign(ts.data(), ts.data() + ts.size());
  } catch (const std::exception&) {
    return "";
  }
  const bool file = ends_with(o.experiment, ".yaml");
  const std::string source =
      file ? o.experiment
           : "--duration " +
                 (o.duration_s > 0.0 ? format_number(o.duration_s, 6) : std::string("(default)"));
  return describe_short_step_windows(short_step_windows(exp, settling), source, !file);
}

}  // namespace

Experiment experiment_for(const RunOptions& o, int n, double T) {
  if (ends_with(o.experiment, ".yaml")) return load_experiment(o.experiment, n, T);
  return make_experiment(o.experiment, n, T, o.duration_s, o.amplitude_rad);
}

nlohmann::json run_summary(const RunOptions& o, const Experiment& exp,
                           const std::vector<PhaseResult>& results,
                           const std::vector<double>& voltage_limit_v, int domain,
                           int process_failures, double launcher_wall_s) {
  nlohmann::json s = summarize(exp, results, o.launch.mode, voltage_limit_v);
  s["launcher_wall_s"] = launcher_wall_s;
  s["domain"] = domain;
  s["feedforward"] = o.launch.feedforward;
  s["ideal_sensors"] = o.launch.ideal_sensors;
  s["process_failures"] = process_failures;
  s["gains_source"] =
      o.gains.empty() ? "designed for this run: " + design_text(o.design) : "the file " + o.gains;
  if (!o.launch.nodes.profile.empty()) s["profile"] = o.launch.nodes.profile;
  if (!o.launch.nodes.qos_file.empty()) s["qos_file"] = o.launch.nodes.qos_file;
  if (!o.launch.nodes.qos_variant.empty()) s["qos_variant"] = o.launch.nodes.qos_variant;
  if (o.annotate_summary) o.annotate_summary(s);
  return s;
}

std::vector<std::string> write_run_outputs(const RunOptions& o, nlohmann::json& s,
                                           const std::vector<PhaseResult>& results,
                                           Timeline* timeline, PendingPlot* plotter) {
  const auto mark = [timeline](const std::string& what) {
    if (timeline) timeline->mark(what);
  };
  const auto write_summary = [&o, &s] {
    std::ofstream js(o.out / "summary.json");
    js << s.dump(1) << "\n";
    if (!js) throw ConfigError((o.out / "summary.json").string() + ": write failed");
  };
  write_summary();
  write_merged_trace(o.out / "trace.csv", results);
  mark("summary and trace written");
  std::vector<std::string> plots;
  if (!o.no_plots) {
    const PlotRun p =
        plotter ? plotter->run()
                : run_plot_script("plot_run.py", {o.out.string()}, o.out / "logs" / "plot.log");
    if (!p.ok) Progress(o.quiet).warn(p.warning);
    plots = files_with_extension(o.out, ".png");
    mark("plots drawn");
  }
  write_report_md(o.out, s, plots);
  write_report_html(o.out, s, plots);
  mark("report written");
  if (timeline) {
    s["timeline_s"] = timeline->to_json();
    write_summary();
  }
  return plots;
}

RunOutcome run_experiment(const RunOptions& o, Interruption* interruption) {
  Timeline timeline;
  LaunchOptions launch = o.launch;
  launch.quiet = o.quiet;
  validate(launch);
  const Progress progress(o.quiet);
  const auto model = plant::RobotModel::load(launch.robot);
  const int n = model.num_joints();
  validate_fault_joints(launch, n);  // before the design, naming --kill-agent / --restart-agent
  RunOutcome outcome;
  outcome.experiment = experiment_for(o, n, model.sample_period_s());
  const Experiment& exp = outcome.experiment;
  fs::create_directories(o.out);

  // Gains: designed here once, before any DDS thread exists (CSDP runs in a forked child), or
  // validated from the user's file; every phase's designer process publishes this file.
  const fs::path gains_path = o.out / "gains.yaml";
  const designer::GainSet gain_set =
      designer::gain_set_for(model, launch.robot, {o.gains, "", o.design_set, o.design});
  designer::write_gains_yaml(gains_path, gain_set);
  timeline.mark(o.gains.empty() ? "gains designed" : "gains read");
  if (o.gains.empty())
    progress.line("designed decentralized gains (" + design_text(o.design) +
                  "): " + gains_path.string());
  const std::string short_windows = short_step_window_warning(o, exp, model, gain_set);
  if (!short_windows.empty()) progress.warn(short_windows);

  // The plotter starts now and waits for the outputs (its start-up overlaps the run).
  std::optional<PendingPlot> plotter;
  if (!o.no_plots) {
    fs::create_directories(o.out / "logs");
    plotter.emplace("plot_run.py", std::vector<std::string>{o.out.string()},
                    o.out / "logs" / "plot.log", o.out / "logs" / "plot.start");
  }
  std::optional<Interruption> own;
  Interruption& stop = interruption ? *interruption : own.emplace();
  const auto run_start = std::chrono::steady_clock::now();
  Phases phases = run_phases(o, launch, exp, n, gains_path, stop, timeline);
  timeline.mark("launcher closed");
  outcome.results = std::move(phases.results);
  const Eigen::VectorXd vmax = model.voltage_limit();
  outcome.summary = run_summary(
      o, exp, outcome.results, std::vector<double>(vmax.data(), vmax.data() + n), phases.domain,
      phases.failures,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count());
  outcome.summary["processes"] = phases.once ? "once" : "per-phase";
  outcome.plots = write_run_outputs(o, outcome.summary, outcome.results, &timeline,
                                    plotter ? &*plotter : nullptr);
  if (o.print_summary) {
    print_summary_table(std::cout, outcome.summary);
    std::cout << "\nwrote " << (o.out / "summary.json").string()
              << ", trace.csv, report.md, report.html"
              << (outcome.plots.empty() ? ""
                                        : " and " + std::to_string(outcome.plots.size()) + " plots")
              << "\n";
  }
  outcome.passed = outcome.summary["checks"]["passed"].get<bool>() && phases.failures == 0;
  return outcome;
}

}  // namespace jointnet::deploy
