// jointnet-plant --mode lockstep|realtime [--duration S] [--robot YAML] [--domain D] ...
// The CVODE plant as one DDS participant: publishes every joint's measured state per tick and
// integrates with the joints' commands (lockstep: waits for all n; realtime: 1 kHz on
// CLOCK_MONOTONIC, each command applied at its arrival instant). Prints a JSON summary on stdout.
#include <iostream>

#include <CLI/CLI.hpp>

#include "jointnet/runtime/plant_node.hpp"
#include "jointnet/dds/realtime_cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"jointnet-plant: the nonlinear arm (CVODE) behind DDS, in lockstep or realtime"};
  jointnet::runtime::PlantNodeOptions o;
  o.robot = JOINTNET_DEFAULT_ROBOT;
  std::string mode = "lockstep";
  app.add_option("--mode", mode, "lockstep (wait for all n commands per tick) or realtime (1 kHz)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--duration", o.duration_s, "run length (s)")->capture_default_str();
  app.add_option("--robot", o.robot, "robot description (YAML naming its URDF)")
      ->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id (default $JOINTNET_DOMAIN or 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--qos-file", o.qos_file,
                 "QoS profile XML (default $JOINTNET_QOS_FILE, else deploy/qos/jointnet_qos.xml)");
  app.add_option("--profile", o.profile,
                 "participant profile (jointnet_default, udp_only, shm_only)")
      ->capture_default_str();
  app.add_flag("--ideal-sensors", o.ideal_sensors, "measured state = true state");
  app.add_option("--trace", o.trace, "per-tick CSV trace output");
  app.add_option("--lockstep-timeout-ms", o.lockstep_timeout_ms,
                 "lockstep: fail if the n commands of a tick take longer (ms)")
      ->check(CLI::Range(1, 3600000))
      ->capture_default_str();
  app.add_option("--no-command-timeout-ms", o.no_command_timeout_ms,
                 "realtime: with no command at all for this long, hold 0 V (ms)")
      ->check(CLI::Range(1, 3600000))
      ->capture_default_str();
  app.add_option("--discovery-timeout-ms", o.discovery_timeout_ms,
                 "fail if n agents are not matched within this time (ms)")
      ->check(CLI::Range(1, 3600000))
      ->capture_default_str();
  app.add_flag("--require-gains", o.require_gains,
               "before tick 0, also wait until every agent reports active gains (AgentStatus)");
  app.add_flag("--quiet", o.quiet, "log only warnings and errors");
  std::string impair;
  app.add_option("--impair", impair,
                 "inject delay/jitter/loss into the plant's readers, e.g. "
                 "delay=2ms,jitter=0.5ms,loss=1%[,dist=normal][,seed=N][,order=free][,topic=command]"
                 " (idl/include/jointnet/dds/impairment.hpp)");
  jointnet::dds::add_realtime_options(app, o.realtime);
  CLI11_PARSE(app, argc, argv);
  o.mode = mode == "realtime" ? jointnet::runtime::PlantMode::kRealtime
                              : jointnet::runtime::PlantMode::kLockstep;
  try {
    o.impairment = jointnet::dds::parse_impairment(impair, "--impair");
    jointnet::dds::Notifier wake;
    jointnet::dds::ShutdownSignal shutdown(wake);  // before any DDS thread exists
    return jointnet::runtime::run_plant(o, wake, shutdown);
  } catch (const std::exception& e) {
    std::cerr << "jointnet-plant: error: " << e.what() << "\n";
    return 1;
  }
}
