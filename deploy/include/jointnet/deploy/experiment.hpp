#pragma once
/// Experiments for `jointnet run`: what reference each joint follows over time (a schedule of
/// reference segments per joint) and which stretches of the run are analysed (step and sine
/// windows). Built in: `paper` (section IV-C: a 10° step on each joint in turn, then 1 Hz 10°
/// sines, 10°(1 − cos) on joint 2), `step` and `sine`; or loaded from a YAML file.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "jointnet/agents/reference.hpp"

namespace jointnet::deploy {

/// 10° in rad, the paper's step and sine amplitude.
inline constexpr double kPaperAmplitudeRad = 0.174533;

/// One stretch of a joint's reference: `spec` holds from spec.start_tick until the next segment's
/// start tick (so a joint can step, come back home, then follow a sine, in one run).
using ReferenceSegment = agents::ReferenceSpec;

/// A stretch of the run whose figures go into the summary.
struct AnalysisWindow {
  enum class Kind { kStep, kSine };
  int joint = 1;          ///< 1..n
  Kind kind = Kind::kStep;
  std::string label;      ///< e.g. "step" or "sine"; also names the plot
  double from_s = 0.0;    ///< step: the step instant; sine: start of the fit (after transients)
  double to_s = 0.0;
  double initial_rad = 0.0;  ///< step: the value before the step
  double step_rad = 0.0;     ///< step: its size
  double frequency_hz = 0.0; ///< sine: the reference frequency
};

struct Experiment {
  std::string name;
  double period_s = 0.001;
  double duration_s = 0.0;
  /// Per joint (index 0 = joint 1), segments sorted by start_tick, the first at tick 0.
  std::vector<std::vector<ReferenceSegment>> schedule;
  std::vector<AnalysisWindow> windows;
  std::uint64_t ticks() const;
};

/// The value of a joint's schedule at tick k: the last segment with start_tick <= k, evaluated
/// at k (agents::reference_at). Real-time safe.
double schedule_at(const std::vector<ReferenceSegment>& schedule, std::uint64_t tick) noexcept;

/// Built-in experiments for n joints at period T. `name`: paper, step or sine. `step` steps
/// every joint at once by `amplitude_rad` for `duration_s` (default 4 s); `sine` runs the sine
/// part of the paper alone. Throws std::invalid_argument on an unknown name.
Experiment make_experiment(const std::string& name, int num_joints, double period_s,
                           double duration_s = 0.0, double amplitude_rad = kPaperAmplitudeRad);

/// Loads a custom experiment (format in deploy/README.md); throws std::runtime_error naming the
/// file, field and value on bad input (unknown kind, joint out of range, non-finite numbers,
/// windows outside the run, ...).
Experiment load_experiment(const std::filesystem::path& yaml, int num_joints, double period_s);

}  // namespace jointnet::deploy
