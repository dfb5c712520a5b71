#include "plant_summary.hpp"

#include "jointnet/deploy/analysis/latency.hpp"
#include "jointnet/deploy/analysis/metrics.hpp"

namespace jointnet::plant {

namespace {

/// The percentiles of per-tick times given in ns, in µs.
nlohmann::json per_tick_us(std::span<const std::int64_t> ns) {
  std::vector<double> us;
  us.reserve(ns.size());
  for (const std::int64_t v : ns) us.push_back(static_cast<double>(v) * 1e-3);
  return deploy::to_json(deploy::percentiles(us));
}

nlohmann::json realtime_json(const std::vector<node::RealtimeItem>& items) {
  nlohmann::json rt = nlohmann::json::array();
  for (const auto& item : items)
    rt.push_back({{"name", item.name},
                  {"requested", item.requested},
                  {"ok", item.ok},
                  {"error", item.error}});
  return rt;
}

nlohmann::json impairment_json(const CommandImpairment& i) {
  return {{"spec", i.spec},
          {"seed", i.seed},
          {"commands_received", i.counts.received},
          {"commands_dropped", i.counts.dropped},
          {"commands_released", i.counts.released},
          {"overflows", i.counts.overflows}};
}

/// The drives: the watchdog and safe law, each joint's counters and the events, in order.
nlohmann::json drives_json(const PlantRunInfo& run, const TickScheduler& s) {
  nlohmann::json per_joint = nlohmann::json::array();
  for (int i = 0; i < s.joints(); ++i) {
    const auto iz = static_cast<std::size_t>(i);
    per_joint.push_back({{"joint", i + 1},
                         {"final", s.drive()[iz] == dds::DriveState::kSafe ? "safe" : "ok"},
                         {"watchdog_trips", s.watchdog_trips()[iz]},
                         {"safe_ticks", s.safe_ticks()[iz]},
                         {"refused_commands", s.refused_per_joint()[iz]},
                         {"command_deadline_misses", s.deadline_misses_per_joint()[iz]},
                         {"command_writers_lost", s.writers_lost_per_joint()[iz]}});
  }
  nlohmann::json events = nlohmann::json::array();
  for (const DriveEvent& e : s.drive_events()) {
    nlohmann::json j = {{"kind", to_string(e.kind)},
                        {"joint", e.joint},
                        {"tick", e.tick},
                        {"t_s", static_cast<double>(e.tick) * run.period_s},
                        {"u_v", e.u_v}};
    j["since_last_command_ms"] =
        e.last_command_ns > 0
            ? nlohmann::json(static_cast<double>(e.at_ns - e.last_command_ns) * 1e-6)
            : nlohmann::json();
    events.push_back(j);
  }
  return {{"watchdog_ms", run.watchdog_ms},
          {"safe_law", describe(run.safe_law)},
          {"per_joint", per_joint},
          {"events", events},
          {"events_dropped", s.counters().drive_events_dropped}};
}

/// The realtime-only figures: command accounting, tick timing and the hop latencies.
void add_realtime(nlohmann::json& j, const TickScheduler& s, const deploy::Trace& trace) {
  const TickCounters& c = s.counters();
  j["missed_commands"] = s.missed_total();
  j["missed_commands_per_joint"] =
      std::vector<std::uint64_t>(s.missed_per_joint().begin(), s.missed_per_joint().end());
  j["late_commands_applied"] = c.late_applied;
  j["safe_held_commands"] = c.safe_held;
  j["zero_voltage_hold_ticks"] = c.all_safe_ticks;
  j["tick_overruns"] = c.overruns;
  j["max_tick_start_lateness_us"] = static_cast<double>(c.max_start_lateness_ns) * 1e-3;
  // The one definition of the loop and hop latencies (jointnet::analysis).
  const deploy::HopLatency h = deploy::hop_samples(trace).summary();
  j["latency_us"] = deploy::to_json(h.loop_us);
  j["plant_to_agent_us"] = deploy::to_json(h.plant_to_agent_us);
  j["agent_compute_us"] = deploy::to_json(h.agent_compute_us);
  j["agent_to_plant_us"] = deploy::to_json(h.agent_to_plant_us);
}

}  // namespace

nlohmann::json plant_summary(const PlantRunInfo& run, const TickScheduler& s,
                             const deploy::Trace& trace) {
  const TickCounters& c = s.counters();
  nlohmann::json j;
  j["mode"] = to_string(s.mode());
  j["exit_code"] = run.exit_code;
  j["session_id"] = run.session_id;
  j["participant_rebuilds"] = run.participant_rebuilds;
  j["joints"] = s.joints();
  j["ticks"] = c.ticks_done;
  j["ticks_planned"] = s.options().ticks;
  j["wall_s"] = run.wall_s;
  j["realtime_factor"] =
      run.wall_s > 0.0 ? static_cast<double>(c.ticks_done) * run.period_s / run.wall_s : 0.0;
  j["stale_commands"] = c.stale;
  j["foreign_commands"] = c.foreign;
  j["bad_value_commands"] = c.bad_value;
  j["qos"] = {{"profile", run.qos_profile},
              {"variant", run.qos_variant.empty() ? "reliable" : run.qos_variant},
              {"event_thread", run.event_thread}};
  j["realtime"] = realtime_json(run.realtime);
  if (run.impairment) j["impairment"] = impairment_json(*run.impairment);
  if (s.mode() == PlantMode::kRealtime) add_realtime(j, s, trace);
  j["physics_per_tick_us"] = per_tick_us(s.physics_ns());
  if (s.mode() == PlantMode::kLockstep) j["tick_wall_us"] = per_tick_us(s.tick_wall_ns());
  j["measure_publish_per_tick_us"] = per_tick_us(s.publish_ns());
  if (!run.status_write_ns.empty()) j["status_write_us"] = per_tick_us(run.status_write_ns);
  j["drives"] = drives_json(run, s);
  j["integrator"] = {{"name", run.integrator},
                     {"steps", run.integrator_steps},
                     {"rhs_evals", run.integrator_rhs_evals},
                     {"reinits", run.integrator_reinits}};
  if (!run.trace_path.empty()) j["trace"] = run.trace_path;
  return j;
}

}  // namespace jointnet::plant
