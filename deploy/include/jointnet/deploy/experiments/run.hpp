#pragma once
/// `jointnet run`: an experiment (jointnet/deploy/experiments/experiment.hpp) on the distributed
/// system, phase by phase through the launcher, and what it means: summary.json, trace.csv, the
/// plots, report.md, the printed table and the checks. `jointnet bench latency`, `bench delay`
/// and the swap experiment run the system through run_experiment() too, so all run it the same
/// way.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "jointnet/deploy/experiments/experiment.hpp"
#include "jointnet/deploy/experiments/report.hpp"
#include "jointnet/deploy/launcher/interruption.hpp"
#include "jointnet/deploy/launcher/launcher.hpp"
#include "jointnet/deploy/launcher/node_commands.hpp"
#include "jointnet/deploy/launcher/plot.hpp"
#include "jointnet/deploy/launcher/timeline.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gain_source.hpp"

namespace jointnet::deploy {

/// Everything `jointnet run` takes, plus the extension points of the other experiments.
struct RunOptions {
  /// How the nodes are started: robot, mode, feedforward, sensors, timeouts, the options every
  /// node gets on its command line (domain, QoS file, profile, QoS variant, real-time settings)
  /// and the impairment of the agents and of the plant. launch.quiet is set from `quiet`.
  LaunchOptions launch;
  std::string experiment = "paper";  ///< paper | step | sine | a custom experiment .yaml
  std::string gains;  ///< a gains file; empty: design (`design`) before any DDS thread
  /// `--design-method`, `--design-delay`, `--design-with-estimator`, `--no-link-velocity`.
  designer::DesignChoice design;
  std::string design_set;  ///< `--design-set`: weight overrides of the design (gain_source.hpp)
  std::filesystem::path out = "jointnet-run";
  double duration_s = 0.0;  ///< length of each phase of a built-in experiment (0: default)
  double amplitude_rad = kPaperAmplitudeRad;
  bool no_plots = false;
  bool quiet = false;         ///< no progress output
  bool print_summary = true;  ///< print the summary table at the end
  PhaseHooks hooks;           ///< called in every phase (see launcher.hpp)
  /// Called after the summary is built and before it is written, to add fields to it.
  std::function<void(nlohmann::json& summary)> annotate_summary;
};

/// What a run produced.
struct RunOutcome {
  nlohmann::json summary;            ///< as written to summary.json
  std::vector<PhaseResult> results;  ///< per phase, with the plant's trace and JSON summary
  Experiment experiment;             ///< the experiment that ran (results point into it)
  std::vector<std::string> plots;    ///< the PNGs written (names in `out`)
  bool passed = false;               ///< every check passed and no process failed
};

/// Parses the experiment the way `jointnet run --experiment` does (built-in name or .yaml file).
/// Throws ConfigError / ConfigError as load_experiment / make_experiment do.
Experiment experiment_for(const RunOptions& options, int num_joints, double period_s);

/// Runs every phase with fresh processes and writes the outputs into options.out (summary.json,
/// trace.csv, phases/, logs/, report.md, PNGs unless no_plots). Prints progress and the summary
/// table unless quiet / !print_summary. `interruption`: the experiment's Ctrl-C watch, or null
/// for one of the run's own (created after the gains are designed). Throws ConfigError on bad
/// input, Interrupted on Ctrl-C, TimeoutError or jointnet::Error when set-up times out or a
/// process fails (with the process's log tail).
RunOutcome run_experiment(const RunOptions& options, Interruption* interruption = nullptr);

/// summary.json of a finished run: summarize() plus the run's settings and process failures.
nlohmann::json run_summary(const RunOptions& options, const Experiment& experiment,
                           const std::vector<PhaseResult>& results,
                           const std::vector<double>& voltage_limit_v, int domain,
                           int process_failures, double launcher_wall_s);

/// Writes summary.json, trace.csv, the plots (unless no_plots) and report.md into options.out;
/// returns the PNG names. Plot failures are warnings, not errors. With a timeline, marks each
/// output written and, at the end, stores the whole timeline as summary["timeline_s"] (and
/// writes summary.json again with it). With a plotter (started with the run), it draws the plots
/// instead of a fresh plot_run.py.
std::vector<std::string> write_run_outputs(const RunOptions& options, nlohmann::json& summary,
                                           const std::vector<PhaseResult>& results,
                                           Timeline* timeline = nullptr,
                                           PendingPlot* plotter = nullptr);

}  // namespace jointnet::deploy
