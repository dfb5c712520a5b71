// `jointnet run`: the product's main job. Runs an experiment on the distributed system through the
// launcher (jointnet/deploy/launcher.hpp): for each phase the plant, n agents and the designer run
// as separate OS processes that talk only over Fast DDS. Writes summary.json, trace.csv, plots and
// report.md, prints a summary table, and exits non-zero if any process or any check failed.
#include <cstdlib>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/deploy/launcher.hpp"

namespace jointnet::cli {

void add_run_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "run an experiment on the distributed system (plant, n agents, designer)");
  auto a = std::make_shared<deploy::RunOptions>();
  a->robot = default_robot_path();
  cmd->add_option("--robot", a->robot, "robot description (YAML naming its URDF)")->capture_default_str();
  cmd->add_option("--mode", a->mode, "realtime (1 kHz on CLOCK_MONOTONIC) or lockstep (deterministic)")->capture_default_str();
  cmd->add_option("--experiment", a->experiment, "paper, step, sine, or a custom experiment .yaml")->capture_default_str();
  cmd->add_option("--feedforward", a->feedforward, "feedforward factor f, u_ff = f Kpm r (the paper used 0.25)")->capture_default_str();
  cmd->add_flag("--ideal-sensors", a->ideal_sensors, "turn every sensor model off");
  cmd->add_option("--gains", a->gains, "a gains file to run instead of a fresh design");
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--domain", a->domain, "DDS domain id (default $JOINTNET_DOMAIN, else 100 + pid % 100)");
  cmd->add_option("--duration", a->duration_s, "length of each phase of a built-in experiment (s)");
  cmd->add_option("--amplitude", a->amplitude_rad, "step / sine amplitude of a built-in experiment (rad)")->capture_default_str();
  cmd->add_option("--rt-priority", a->rt_priority, "run plant and agents under SCHED_FIFO at PRIORITY (root)");
  cmd->add_option("--qos-file", a->qos_file, "QoS profile XML for every process (default: deploy/qos/jointnet_qos.xml)");
  cmd->add_option("--profile", a->profile, "participant profile for every process (default jointnet_default)");
  cmd->add_option("--lockstep-timeout-ms", a->lockstep_timeout_ms, "lockstep: fail if a tick's commands take longer")->capture_default_str();
  cmd->add_option("--setup-timeout", a->setup_timeout_s, "seconds allowed for discovery and set-up per phase")->capture_default_str();
  cmd->add_flag("--no-plots", a->no_plots, "skip the PNG plots");
  cmd->add_flag("--quiet", a->quiet, "print only the summary");
  cmd->callback([a] {
    deploy::RunOutcome outcome;
    try {
      outcome = deploy::run_experiment(*a);
    } catch (const deploy::Interrupted&) {
      dds::clean_shm();
      std::cerr << "\njointnet run: interrupted; every process was stopped\n";
      std::exit(130);
    }
    if (!outcome.passed) {
      std::cerr << "jointnet run: FAILED (see the checks above)\n";
      std::exit(1);
    }
  });
}

}  // namespace jointnet::cli
