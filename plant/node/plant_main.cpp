// jointnet-plant --mode lockstep|realtime [--duration S] [--robot YAML] [--domain D] ...
// The CVODE plant as one DDS participant: publishes every joint's measured state per tick and
// integrates with the joints' commands (lockstep: waits for all n; realtime: 1 kHz on
// CLOCK_MONOTONIC, each command applied at its arrival instant). Prints a JSON summary on stdout.
#include <iostream>

#include <CLI/CLI.hpp>

#include "jointnet/node/options.hpp"
#include "jointnet/paths.hpp"
#include "plant_node.hpp"

int main(int argc, char** argv) {
  namespace jn = jointnet;
  CLI::App app{"jointnet-plant: the nonlinear arm (CVODE) behind DDS, in lockstep or realtime"};
  jn::plant::PlantNodeOptions o;
  std::string mode = "lockstep";
  app.add_option("--mode", mode, "lockstep (wait for all n commands per tick) or realtime (1 kHz)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--duration", o.duration_s, "run length (s)")->capture_default_str();
  app.add_option("--phase-durations", o.phase_durations_s,
                 "lockstep: run these phases (s each, comma separated) one after the other in "
                 "this process, each a new session from home that starts once every agent runs "
                 "reference version <phase number>; one JSON summary line per phase; --trace "
                 "must contain {phase}")
      ->delimiter(',');
  app.add_option("--robot", o.robot,
                 "robot description (YAML naming its URDF; default share/jointnet/models/"
                 "compact_arm.yaml)");
  jn::node::add_node_options(app, o.node);
  app.add_flag("--ideal-sensors", o.ideal_sensors, "measured state = true state");
  std::string integrator = jn::plant::integrator_name(o.integrator);
  app.add_option("--integrator", integrator,
                 "cvode (variable step, error control) or arkode-erk (ARKODE explicit RK4, one "
                 "fixed step per sample: fastest)")
      ->check(CLI::IsMember({"cvode", "arkode-erk"}))
      ->capture_default_str();
  app.add_option("--trace", o.trace, "per-tick CSV trace output");
  app.add_option("--lockstep-timeout-ms", o.lockstep_timeout_ms,
                 "lockstep: fail if the n commands of a tick take longer (ms)")
      ->check(CLI::Range(1, 3600000))
      ->capture_default_str();
  app.add_option("--watchdog-ms", o.watchdog_ms,
                 "realtime: a joint without a command (computed with gains) this long goes to its "
                 "safe law (ms)")
      ->check(CLI::Range(1, 3600000))
      ->capture_default_str();
  std::string safe_law = "zero";
  app.add_option("--safe-law", safe_law,
                 "what a safe drive applies: zero (0 V) or damping:KDM (u = -KDM * motor "
                 "velocity within +-V_max, KDM in V s/rad)")
      ->capture_default_str();
  app.add_option("--status-period-ms", o.status_period_ms,
                 "PlantStatus period on jointnet/plant/status, also sent on change (ms; 0: none)")
      ->check(CLI::Range(0, 60000))
      ->capture_default_str();
  app.add_option("--discovery-timeout-ms", o.discovery_timeout_ms,
                 "fail if n agents are not matched within this time (ms)")
      ->check(CLI::Range(1, 3600000))
      ->capture_default_str();
  app.add_flag("--require-gains", o.require_gains,
               "before tick 0, also wait until every agent reports active gains (AgentStatus)");
  if (const auto rc = jointnet::node::parse_command_line(app, argc, argv)) return *rc;
  o.mode = mode == "realtime" ? jn::plant::PlantMode::kRealtime : jn::plant::PlantMode::kLockstep;
  o.integrator = jn::plant::integrator_from_name(integrator);
  return jn::node::run_main("jointnet-plant", [&] {
    o.safe_law = jn::plant::parse_safe_law(safe_law);  // ConfigError names --safe-law
    if (o.robot.empty()) o.robot = jn::default_robot_file().string();
    jn::dds::Notifier wake;
    jn::node::ShutdownSignal shutdown(wake);  // before any DDS thread exists
    return jn::plant::run_plant(o, wake, shutdown);
  });
}
