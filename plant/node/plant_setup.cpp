#include "plant_setup.hpp"

#include <cmath>
#include <random>

#include "jointnet/plant/linearization.hpp"
#include "jointnet/text.hpp"

namespace jointnet::plant {

/// The ticks of a run of `duration_s` at period `period_s`. Throws ConfigError naming --duration.
std::uint64_t plan_ticks(double duration_s, double period_s) {
  if (!std::isfinite(duration_s) || duration_s <= 0.0)
    throw ConfigError("--duration " + format_number(duration_s) +
                      ": expected a finite duration > 0 (s)");
  const auto ticks = static_cast<std::uint64_t>(std::llround(duration_s / period_s));
  if (ticks == 0)
    throw ConfigError("--duration " + format_number(duration_s) +
                      " is shorter than one sample period (" + format_number(period_s) + " s)");
  return ticks;
}

/// The scheduler of this run: its timing, the drive watchdog and safe law, each joint's voltage
/// limit and the home equilibrium's holding voltage as every drive's voltage before its first
/// command (the same plant::static_equilibrium the in-process loop starts from).
TickSchedulerOptions scheduler_options(const PlantNodeOptions& o, const RobotModel& model,
                                       double duration_s) {
  TickSchedulerOptions s;
  const int n = model.num_joints();
  s.mode = o.mode;
  s.joints = n;
  s.ticks = plan_ticks(duration_s, model.sample_period_s());
  s.period_ns = static_cast<std::int64_t>(std::llround(model.sample_period_s() * 1e9));
  s.lockstep_timeout_ns = std::int64_t{o.lockstep_timeout_ms} * 1000000;
  s.watchdog_ns = std::int64_t{o.watchdog_ms} * 1000000;
  s.safe_law = o.safe_law.law;
  s.damping_v_s_per_rad = o.safe_law.damping_v_s_per_rad;
  const Eigen::VectorXd vmax = model.voltage_limit();
  s.voltage_limit_v.assign(vmax.data(), vmax.data() + n);
  const Eigen::VectorXd hold = static_equilibrium(model, Eigen::VectorXd::Zero(n)).u;
  s.initial_u.assign(hold.data(), hold.data() + n);
  return s;
}

void check_phases(const PlantNodeOptions& o) {
  if (o.phase_durations_s.empty()) return;
  if (o.mode != PlantMode::kLockstep)
    throw ConfigError("--phase-durations: only in lockstep (--mode lockstep), not with --mode " +
                      std::string(to_string(o.mode)));
  for (std::size_t i = 0; i < o.phase_durations_s.size(); ++i) {
    const double d = o.phase_durations_s[i];
    if (!std::isfinite(d) || d <= 0.0)
      throw ConfigError("--phase-durations: phase " + std::to_string(i + 1) + " has " +
                        format_number(d) + " s: expected a finite duration > 0 (s)");
  }
  if (o.phase_durations_s.size() > 1 && !o.trace.empty() &&
      o.trace.find("{phase}") == std::string::npos)
    throw ConfigError("--trace " + o.trace + ": with " +
                      std::to_string(o.phase_durations_s.size()) +
                      " phases (--phase-durations) it must contain {phase}, replaced by the "
                      "phase's number, e.g. trace_{phase}.csv");
}

std::string phase_trace_path(const std::string& trace, std::size_t phase) {
  const auto at = trace.find("{phase}");
  if (at == std::string::npos) return trace;
  return trace.substr(0, at) + std::to_string(phase) + trace.substr(at + 7);
}

/// A fresh nonzero plant session id (JointState.session_id): agents take a new value as a new
/// plant run.
std::uint64_t new_session_id() {
  std::random_device rd;
  std::uint64_t id = 0;
  while (id == 0) id = (std::uint64_t{rd()} << 32) ^ rd();
  return id;
}

/// The impairment shim's counters over the command readers, for the summary.
CommandImpairment command_impairment(const dds::ImpairmentSpec& spec,
                                     dds::JointReaders<dds::CommandTopic>& readers) {
  CommandImpairment imp{dds::describe(spec), spec.seed, {}};
  for (int i = 1; i <= readers.joints(); ++i) {
    const auto c = readers.at(static_cast<std::uint16_t>(i)).impairment_counts();
    imp.counts.received += c.received;
    imp.counts.dropped += c.dropped;
    imp.counts.released += c.released;
    imp.counts.overflows += c.overflows;
  }
  return imp;
}

}  // namespace jointnet::plant
