#pragma once
/// Experiments for `jointnet run`: a sequence of phases, each a separate closed-loop run from the
/// home equilibrium with fresh agents (as the paper's Figs. 3-10 are separate tests), in which
/// every joint follows one reference spec (computed by its agent: no traffic per tick), plus the
/// stretches of each phase that go into the summary (step and sine windows).
///
/// Built in: `paper` (section IV-C: a 10° step on each joint in turn, then 1 Hz 10° sines on every
/// joint but joint 2, which follows 10°(1 − cos)), `step` (all joints at once) and `sine`; or a
/// YAML file (format in deploy/README.md).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "jointnet/agents/reference.hpp"
#include "jointnet/deploy/launcher/references.hpp"  // reference_sample()

namespace jointnet::deploy {

/// 10° in rad, the paper's step and sine amplitude.
inline constexpr double kPaperAmplitudeRad = 0.174533;
/// Every built-in phase holds home for this long first: the agents start with z = 0 while the
/// plant starts at the gravity equilibrium, so the integrators first build the holding voltage.
inline constexpr double kSettleS = 2.0;

/// A stretch of a phase whose figures go into the summary (times from the phase's start).
struct AnalysisWindow {
  enum class Kind { kStep, kSine };
  int joint = 1;  ///< 1..n
  Kind kind = Kind::kStep;
  std::string label;    ///< "step", "sine" or "cosine"
  double from_s = 0.0;  ///< step: the step instant; sine: start of the fit (after transients)
  double to_s = 0.0;
  double initial_rad = 0.0;   ///< step: the reference before the step
  double step_rad = 0.0;      ///< step: its size
  double frequency_hz = 0.0;  ///< sine: the reference frequency
};

/// One closed-loop run.
struct Phase {
  std::string name;  ///< e.g. "step_j1", "sine"
  double duration_s = 0.0;
  std::vector<agents::ReferenceSpec> references;  ///< one per joint (index 0 = joint 1)
  std::vector<AnalysisWindow> windows;
  std::uint64_t ticks(double period_s) const;
};

struct Experiment {
  std::string name;
  double period_s = 0.001;
  std::vector<Phase> phases;
  double duration_s() const;  ///< sum of the phases
};

/// Built-in experiments for n joints at period T. `name`: paper, step or sine. `duration_s` > 0
/// overrides each phase's length; `amplitude_rad` the step/sine size. Throws
/// ConfigError on an unknown name or bad numbers.
Experiment make_experiment(const std::string& name, int num_joints, double period_s,
                           double duration_s = 0.0, double amplitude_rad = kPaperAmplitudeRad);

/// The `settled` check of a step window (step_metrics) wants the response inside its ±2 % band over
/// the window's last 10 %. A joint whose designed settling time is t_s passes it reliably only in
/// a window of at least kStepWindowMargin · t_s / 0.9: a realtime run's jitter and the arm's
/// nonlinearity move the real settling instant by a fraction of t_s.
inline constexpr double kStepWindowMargin = 1.3;

/// One step window too short for its joint's designed settling time.
struct ShortStepWindow {
  std::string phase;
  int joint = 1;
  double window_s = 0.0;         ///< to_s − from_s
  double settling_s = 0.0;       ///< the design's settling time of the joint
  double needed_window_s = 0.0;  ///< kStepWindowMargin · settling_s / 0.9
};

/// The step windows of `e` shorter than their joint's designed settling time needs
/// (`settling_s`: one per joint, s; designer::step_settling_time_s; a NaN joint is skipped).
std::vector<ShortStepWindow> short_step_windows(const Experiment& e,
                                                const std::vector<double>& settling_s);

/// One line for people about the shortest of `short` (non-empty), naming where the window comes
/// from (`source`: "--duration 3" or the experiment file) and, for a built-in experiment
/// (`duration_option`), the --duration that would do: e.g. "--duration 3: the step window
/// of phase step is 1 s, but joint 2 settles (2 %) in 1.48 s by its design, and `settled` judges
/// the window's last 10 %, where the joint is still settling: the check fails or passes by
/// chance; give --duration 4.5 or more". Empty for no window.
std::string describe_short_step_windows(const std::vector<ShortStepWindow>& short_windows,
                                        const std::string& source, bool duration_option);

/// Loads a custom experiment; throws ConfigError naming the file, field and value on bad
/// input (unknown fields or kinds, a joint out of range, non-finite numbers, windows outside the
/// phase, a sine without a frequency, ...).
Experiment load_experiment(const std::filesystem::path& yaml, int num_joints, double period_s);

}  // namespace jointnet::deploy
