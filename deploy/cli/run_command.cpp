// `jointnet run`: an experiment on the distributed system (jointnet/deploy/experiments/run.hpp),
// with --swap-at the swap experiment (swap.hpp). Prints the summary table; exits 0 if every
// check passed, ExitCode::kChecksFailed if one failed.
#include <iostream>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "design_options.hpp"
#include "jointnet/dds/impairment.hpp"
#include "jointnet/deploy/experiments/run.hpp"
#include "jointnet/deploy/experiments/swap.hpp"
#include "jointnet/deploy/placement/netns.hpp"
#include "jointnet/plant/simulator.hpp"
#include "tick_scheduler.hpp"  // plant::parse_safe_law (jointnet::plant_core)

namespace jointnet::cli {
namespace {

struct RunCommand {
  deploy::RunOptions run;
  deploy::SwapSpec swap;
  std::string deploy;  ///< --deploy: a placement file
};

void add_launch_options(CLI::App& cmd, deploy::LaunchOptions& l) {
  cmd.add_option("--robot", l.robot,
                 "robot description (YAML naming its URDF), or chain:N (a synthetic N-joint chain)")
      ->capture_default_str()
      ->transform(robot_spec());
  cmd.add_option("--mode", l.mode,
                 "realtime (1 kHz on CLOCK_MONOTONIC) or lockstep (deterministic)")
      ->capture_default_str();
  cmd.add_option("--feedforward", l.feedforward,
                 "feedforward factor f, u_ff = f Kpm r (the paper used 0.25)")
      ->capture_default_str();
  cmd.add_flag("--ideal-sensors", l.ideal_sensors, "turn every sensor model off");
  cmd.add_option_function<std::string>(
      "--integrator",
      [&l](const std::string& s) {
        plant::integrator_from_name(s, "--integrator");  // throws naming the option and value
        l.plant_args.insert(l.plant_args.end(), {"--integrator", s});
      },
      "the plant's integrator: cvode (the default) | arkode-erk (passed to jointnet-plant)");
  cmd.add_option(
      "--domain", l.nodes.domain,
      "DDS domain id (default $JOINTNET_DOMAIN, else 0, ROS 2's default; the next free one "
      "when another run on this host uses it)");
  cmd.add_option("--rt-priority", l.nodes.realtime.rt_priority,
                 "run plant and agents under SCHED_FIFO at PRIORITY (root)");
  cmd.add_option_function<std::string>(
         "--dds-event-thread", [&l](const std::string& s) { l.nodes.dds_event_low = s == "low"; },
         "Fast DDS's event thread in the plant and the agents: keep (the default), or low (nice "
         "19, no effect under --rt-priority): a faster lockstep tick, but a node may abort when "
         "a peer leaves (a Fast DDS 2.9 race), and a realtime loop stalls behind it beside other "
         "busy processes; deploy/README.md")
      ->check(CLI::IsMember({"keep", "low"}));
  cmd.add_option(
      "--qos-file", l.nodes.qos_file,
      "QoS profile XML for every process (default: share/jointnet/qos/jointnet_qos.xml)");
  cmd.add_option("--profile", l.nodes.profile,
                 "participant profile for every process (default jointnet_default)");
  cmd.add_option("--secure", l.nodes.secure,
                 "DDS-Security for every process, each with its own identity of this `jointnet "
                 "security init` directory")
      ->check(CLI::ExistingDirectory);
  cmd.add_option("--lockstep-timeout-ms", l.lockstep_timeout_ms,
                 "lockstep: fail if a tick's commands take longer")
      ->capture_default_str();
  cmd.add_option("--setup-timeout", l.setup_timeout_s,
                 "seconds allowed for discovery and set-up per phase")
      ->capture_default_str();
  cmd.add_option("--processes", l.processes,
                 "auto|once|per-phase: once runs every phase with one set of processes (a new "
                 "plant session per phase; lockstep without fault injection, --deploy or "
                 "--swap-at), per-phase starts fresh processes for each phase; auto (the "
                 "default) is once where that fits")
      ->check(CLI::IsMember({"auto", "once", "per-phase"}))
      ->capture_default_str();
  // Delay/jitter/loss injection: checked here (naming the option), passed to the nodes as --impair.
  cmd.add_option_function<std::string>(
      "--impair-agents",
      [&l](const std::string& s) {
        dds::parse_impairment(s, "--impair-agents");  // throws naming the option and the key
        l.impair_agents = s;
      },
      "inject delay/jitter/loss into every agent's readers, e.g. "
      "delay=2ms,jitter=0.5ms,loss=1%,topic=state "
      "(deploy/README.md, \"Delay, jitter and loss injection\")");
  cmd.add_option_function<std::string>(
      "--impair-plant",
      [&l](const std::string& s) {
        dds::parse_impairment(s, "--impair-plant");
        l.impair_plant = s;
      },
      "inject delay/jitter/loss into the plant's readers, e.g. delay=5ms,topic=command");
}

/// --on-fault and the fault injection (issue 12), checked here naming the option.
void add_fault_options(CLI::App& cmd, deploy::LaunchOptions& l) {
  cmd.add_option_function<std::string>(
      "--on-fault",
      [&l](const std::string& s) { l.on_fault = deploy::parse_on_fault(s, "--on-fault"); },
      "continue|stop: an agent that ends while the plant runs; continue (the default in "
      "realtime) records the fault and judges the checks on the other joints, stop (the default "
      "in lockstep) fails the run");
  // The plant's drive watchdog and safe law, checked here naming the option and value and
  // passed to jointnet-plant (its summary's drives: watchdog_ms, safe_law).
  cmd.add_option_function<int>(
      "--watchdog-ms",
      [&l](int ms) {
        if (ms < 1 || ms > 3'600'000)
          throw ConfigError("--watchdog-ms = " + std::to_string(ms) +
                            " is out of range (1..3600000 ms)");
        l.plant_args.insert(l.plant_args.end(), {"--watchdog-ms", std::to_string(ms)});
      },
      "realtime: a joint without a command this long goes to its safe law (ms; the plant's "
      "default 20)");
  cmd.add_option_function<std::string>(
      "--safe-law",
      [&l](const std::string& s) {
        plant::parse_safe_law(s);  // throws naming the option and the value
        l.plant_args.insert(l.plant_args.end(), {"--safe-law", s});
      },
      "what a drive without its controller applies: zero (0 V, the default) or damping:KDM "
      "(u = -KDM * motor velocity within +-V_max, KDM in V s/rad)");
  cmd.add_option_function<std::vector<std::string>>(
         "--kill-agent",
         [&l](const std::vector<std::string>& v) {
           for (const auto& s : v)
             l.kill_agents.push_back(deploy::parse_agent_event(s, "--kill-agent"));
         },
         "fault injection: kill -9 agent J at S wall seconds after each phase's plant started, "
         "e.g. 2@4.0 (repeatable; realtime)")
      ->allow_extra_args(false);
  cmd.add_option_function<std::vector<std::string>>(
         "--restart-agent",
         [&l](const std::vector<std::string>& v) {
           for (const auto& s : v)
             l.restart_agents.push_back(deploy::parse_agent_event(s, "--restart-agent"));
         },
         "fault injection: start a fresh agent J at S s if agent J has ended, e.g. 2@4.5 "
         "(repeatable; realtime)")
      ->allow_extra_args(false);
}

void add_swap_options(CLI::App& cmd, deploy::SwapSpec& sw) {
  cmd.add_option(
      "--swap-at", sw.at_s,
      "swap the gains live at this simulated time of every phase (s; exact tick in lockstep)");
  auto* gains =
      cmd.add_option("--swap-gains", sw.source.gains_file, "--swap-at: the new gains file");
  auto* weights =
      cmd.add_option("--swap-weights", sw.source.weights_file,
                     "--swap-at: design the new gains from this YAML's design: section");
  auto* set = cmd.add_option("--swap-set", sw.source.set,
                             "--swap-at: design with these weight overrides, e.g. Q5=2,R=1,1,1,1");
  gains->excludes(weights)->excludes(set);
  cmd.add_flag("--swap-no-bumpless", sw.no_bumpless, "--swap-at: switch without bumpless transfer");
  cmd.add_flag("--swap-force", sw.force, "--swap-at: apply a set that fails the stability checks");
}

}  // namespace

void add_run_command(CLI::App& app, ExitCode& exit_code) {
  auto* cmd = app.add_subcommand(
      "run", "run an experiment on the distributed system (plant, n agents, designer)");
  auto c = std::make_shared<RunCommand>();
  deploy::RunOptions& r = c->run;
  r.launch.robot = default_robot_path();
  add_launch_options(*cmd, r.launch);
  add_fault_options(*cmd, r.launch);
  cmd->add_option("--experiment", r.experiment, "paper, step, sine, or a custom experiment .yaml")
      ->capture_default_str();
  auto* gains =
      cmd->add_option("--gains", r.gains, "a gains file to run instead of a fresh design");
  // The design options (also for the --swap-weights/--swap-set set).
  for (CLI::Option* d : designer::add_design_options(*cmd, r.design)) d->excludes(gains);
  cmd->add_option("--design-set", r.design_set,
                  "design with these overrides of the robot YAML's design: weights, e.g. "
                  "integrator_on=link_position or Q5=2,R=1,1,1,1 (as jointnet swap --set)")
      ->excludes(gains);
  cmd->add_option("--out", r.out, "output folder")->capture_default_str();
  cmd->add_option("--duration", r.duration_s, "length of each phase of a built-in experiment (s)");
  cmd->add_option("--amplitude", r.amplitude_rad,
                  "step / sine amplitude of a built-in experiment (rad)")
      ->capture_default_str();
  cmd->add_flag("--no-plots", r.no_plots, "skip the PNG plots");
  cmd->add_flag("--quiet", r.quiet, "print only the summary");
  add_swap_options(*cmd, c->swap);
  cmd->add_option("--deploy", c->deploy,
                  "run on this placement's deployment (deploy/placements/*.yaml): every node in "
                  "its own network namespace (brought up and down by the run unless it is up)");
  cmd->callback([c, &exit_code] {
    std::optional<deploy::DeploymentRun> placed;  // before any thread or participant
    if (!c->deploy.empty()) placed.emplace(c->deploy, c->run.launch, c->run.out / "logs");
    if (c->swap.source.gains_file.empty()) c->swap.source.design = c->run.design;
    const deploy::RunOutcome outcome = c->swap.requested()
                                           ? deploy::run_swap_experiment(c->run, c->swap).run
                                           : deploy::run_experiment(c->run);
    if (!outcome.passed) {
      std::cerr << "jointnet run: FAILED (see the checks above)\n";
      exit_code = ExitCode::kChecksFailed;
    }
  });
}

}  // namespace jointnet::cli
