#pragma once
/// What jointnet-plant sets a run up from: the scheduler's options (timing, drive watchdog, safe
/// law, voltage limits and the holding voltage every drive starts with), the session id and the
/// impairment counters of its command readers. Part of the node shell; not real-time code.

#include <cstddef>
#include <cstdint>
#include <string>

#include "jointnet/dds/participant.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "plant_node.hpp"
#include "plant_summary.hpp"
#include "tick_scheduler.hpp"

namespace jointnet::plant {

/// The ticks of a run of `duration_s` at period `period_s` (s). Throws ConfigError naming
/// --duration when it is not finite and > 0 or shorter than one period.
std::uint64_t plan_ticks(double duration_s, double period_s);

/// The scheduler of this run: the mode and timeouts of `o`, the watchdog and safe law, each
/// joint's voltage limit and, as every drive's voltage before its first command, the holding
/// voltage of the home equilibrium (plant::static_equilibrium at q = 0, the same the in-process
/// loop starts from). Throws ConfigError as plan_ticks and TickScheduler do.
TickSchedulerOptions scheduler_options(const PlantNodeOptions& o, const RobotModel& model,
                                       double duration_s);

/// Checks --phase-durations against the other options: lockstep only, each phase finite and
/// > 0, and a --trace that names where each phase's trace goes ("{phase}" in it). Throws
/// ConfigError naming the option and the value.
void check_phases(const PlantNodeOptions& o);

/// `trace` with "{phase}" replaced by `phase` (1-based); `trace` itself if it has none.
std::string phase_trace_path(const std::string& trace, std::size_t phase);

/// A fresh nonzero plant session id (JointState.session_id): agents take a new value as a new
/// plant run.
std::uint64_t new_session_id();

/// The impairment shim's counters summed over the command readers, for the summary.
CommandImpairment command_impairment(const dds::ImpairmentSpec& spec,
                                     dds::JointReaders<dds::CommandTopic>& readers);

}  // namespace jointnet::plant
