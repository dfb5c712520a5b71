#pragma once
/// `jointnet bench delay`: sweeps an injected loop delay over realtime step experiments run
/// through the launcher (the impairment shim on the plant's command readers), and puts beside each
/// measured point the prediction of the designer's linear model with that loop delay
/// (jointnet/designer/delay.hpp): spectral radius, stable or not, step metrics, and the delay
/// margin from the frequency response.
///
/// Effective delay. Realtime mode already delays the loop by a fraction of a period (state publish
/// → agent → command applied at its arrival instant inside the sample). The plant records where in
/// time every command took effect relative to the start of the tick it answers
/// (Trace::apply_offset_s); its median over the step window is the point's effective loop delay
/// (injected + the loop's own latency), and the prediction is taken at the nearest whole number
/// of samples of it.
///
/// Stability (measured): judge_stability (jointnet/deploy/analysis/stability.hpp).

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "jointnet/deploy/analysis/stability.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gain_source.hpp"

namespace jointnet::deploy {

/// Options of run_delay_sweep().
struct DelaySweepOptions {
  std::string robot;                ///< robot YAML
  std::vector<double> delays_s;     ///< injected delays (s), each >= 0
  bool refine = true;               ///< add injected delays around the predicted margin
  double duration_s = 6.0;          ///< each run: 2 s settle + the step window (s)
  double amplitude_rad = 0.174533;  ///< step on every joint at once (rad)
  double jitter_s = 0.0;            ///< passed to the shim (uniform, s)
  double loss = 0.0;                ///< passed to the shim (fraction)
  std::uint64_t seed = 1;           ///< the shim's seed
  /// Every sensor model off (true state measured): the loop the prediction models. With the
  /// sensor models on, the 3rd-order 20 Hz Butterworth velocity estimator adds phase lag near the
  /// delay-margin crossover that the linear model does not contain.
  bool ideal_sensors = false;
  int rt_priority = 0;        ///< SCHED_FIFO priority of the plant and the agents (0: off)
  std::optional<int> domain;  ///< nullopt: $JOINTNET_DOMAIN, else 100 + pid % 100
  std::string gains;          ///< a gains file; empty: design (`design`) once for all runs
  /// `--design-method`, `--design-delay`, `--design-with-estimator`, `--no-link-velocity`.
  designer::DesignChoice design;
  std::filesystem::path out = "jointnet-bench-delay";
  bool plots = true;
  bool quiet = false;
};

/// Checks the options; throws ConfigError naming --delays, --duration, --jitter or --loss.
void validate(const DelaySweepOptions& options);

/// What a sweep produced.
struct DelaySweepResult {
  nlohmann::json sweep;                 ///< delay_sweep.json
  std::filesystem::path json_path;      ///< delay_sweep.json
  std::filesystem::path markdown_path;  ///< delay_sweep.md
  std::filesystem::path plot_path;      ///< delay_sweep.png (empty if not plotted)
};

/// Runs the sweep: designs (or loads) the gains once, predicts the margin and each point, runs
/// one realtime `step` experiment per injected delay (shim: delay=D,topic=command on the plant),
/// measures, and writes delay_sweep.json, delay_sweep.md and (plots) delay_sweep.png into
/// options.out (one sub-folder per run). Throws ConfigError on bad options, Interrupted on
/// Ctrl-C; a run that fails is recorded as such (not thrown).
DelaySweepResult run_delay_sweep(const DelaySweepOptions& options);

/// The injected delays of a sweep (s): `given`, plus, with `refine` and a finite predicted
/// margin (margin_samples in 0..999), margin − 1 … margin + 2 samples of `period_s`; sorted,
/// without duplicates (1 ns apart or less).
std::vector<double> sweep_delays(std::vector<double> given, bool refine, int margin_samples,
                                 double period_s);

/// What the trace of one step run measures: effective delay (median, p10, p90 of where the
/// commands of the step window took effect), stability (judge_stability), per-joint step
/// metrics (when stable) and RMS error of r − q after the step in deviations from the pre-step
/// equilibrium (as the linear prediction). `t_step` (s) and `amplitude_rad` of the step;
/// `voltage_limit_v` per joint.
nlohmann::json measure_step_run(const Trace& trace, const std::vector<double>& voltage_limit_v,
                                double t_step, double amplitude_rad);

/// The measured margin of a sweep's points (each {"injected_delay_s", "measured": {"stable",
/// "effective_delay_s"?}}): the largest effective delay below which every point was stable, the
/// first unstable one, in s and samples of `period_s`, margin_samples = floor(last stable /
/// T), and whether it is within one sample of `predicted_margin_samples` (`finite_margin`: the
/// prediction is finite) with the bracket closed within one sample above it.
nlohmann::json measured_margin(const nlohmann::json& points, double period_s,
                               int predicted_margin_samples, bool finite_margin);

/// A delay as a folder-name label: "2ms", "0.5ms" (ms, 6 significant digits).
std::string delay_label(double delay_s);

/// Parses a delay list "0,1,2,5,10,20ms" or "0ms,1.5ms,2000us" (a unit on the last item applies
/// to the items without one; accepted units ns, us, ms, s). Returns seconds. Throws
/// ConfigError naming `option` and the bad item (no unit at all, unknown unit,
/// negative, non-finite, empty list).
std::vector<double> parse_delay_list(const std::string& text,
                                     const std::string& option = "--delays");

/// The markdown table of a sweep's JSON (as written to delay_sweep.md).
std::string delay_sweep_markdown(const nlohmann::json& sweep);

}  // namespace jointnet::deploy
