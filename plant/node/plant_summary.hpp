#pragma once
/// The plant node's one-line JSON summary, as a pure function of the run: the scheduler's
/// counters and per-tick statistics, the trace, and what the shell knows about the process.
/// Every figure comes from the run analysis (jointnet::analysis): the loop and per-hop latencies
/// from hop_samples(trace), every percentile from percentiles() and to_json(Percentiles), so the
/// plant's JSON, summary.json and `jointnet bench latency` agree for the same trace.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "jointnet/dds/impairment.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/node/realtime.hpp"
#include "tick_scheduler.hpp"

namespace jointnet::plant {

/// The impairment shim's counters over the plant's command readers.
struct CommandImpairment {
  std::string spec;  ///< as dds::describe() gives it
  std::uint64_t seed = 0;
  dds::ImpairmentCounts counts;  ///< summed over the joints' command readers
};

/// What the summary reports beyond the scheduler and the trace.
struct PlantRunInfo {
  int exit_code = 0;
  double wall_s = 0.0;                        ///< wall time of the ticks (s)
  double period_s = 0.0;                      ///< T (s)
  std::uint64_t session_id = 0;               ///< the plant session (JointState.session_id)
  int watchdog_ms = 0;                        ///< the drive watchdog (--watchdog-ms)
  SafeLawSpec safe_law;                       ///< the safe law (--safe-law)
  std::vector<std::int64_t> status_write_ns;  ///< each PlantStatus write (ns); empty: none
  std::string qos_profile;                    ///< the participant profile
  std::string event_thread;  ///< what was done to Fast DDS's event thread (describe())
  std::string qos_variant;   ///< loop QoS variant ("" = the default, reported "reliable")
  std::vector<node::RealtimeItem> realtime;     ///< the real-time settings tried
  std::optional<CommandImpairment> impairment;  ///< set when the shim was active
  std::string integrator = "cvode";             ///< the integrator's name (--integrator)
  long integrator_steps = 0, integrator_rhs_evals = 0,
       integrator_reinits = 0;             ///< its work counters (CVODE's or ARKODE's)
  std::string trace_path;                  ///< the trace CSV written ("" = none)
  std::uint64_t participant_rebuilds = 0;  ///< DDS participants re-created after a freeze
};

/// The summary: mode, exit_code, session_id, participant_rebuilds, joints, ticks (done),
/// ticks_planned, wall_s, realtime_factor, stale_commands, foreign_commands, bad_value_commands,
/// qos {profile, variant}, realtime [...], impairment {...}, physics_per_tick_us and
/// measure_publish_per_tick_us, status_write_us (when PlantStatus was published) and drives
/// {watchdog_ms, safe_law, per_joint [{joint, final, watchdog_trips, safe_ticks, refused_commands,
/// command_deadline_misses, command_writers_lost}], events [{kind, joint, tick, t_s,
/// since_last_command_ms, u_v}], events_dropped}; lockstep adds tick_wall_us; realtime
/// adds missed_commands (+ _per_joint), late_commands_applied, safe_held_commands,
/// zero_voltage_hold_ticks (ticks with every drive in its safe law),
/// tick_overruns, max_tick_start_lateness_us and the hop latencies latency_us,
/// plant_to_agent_us, agent_compute_us, agent_to_plant_us (from `trace`); integrator {name,
/// steps, rhs_evals, reinits}; trace (the path, when written). Each percentile object is
/// to_json(percentiles(samples)): count, p50, p90, p99, p999, max (µs; null when count is 0).
nlohmann::json plant_summary(const PlantRunInfo& run, const TickScheduler& scheduler,
                             const deploy::Trace& trace);

}  // namespace jointnet::plant
