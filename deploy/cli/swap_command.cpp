// `jointnet swap`: check a new gain set and swap it into the running system
// (jointnet/deploy/experiments/live_swap.hpp), a client of the designer node.
//
// Exit codes (jointnet::ExitCode): 0 committed (every joint switched at the activation tick),
// 2 refused by a check (nothing sent to any agent), 3 aborted (an agent did not stage in time; no
// joint switched), 4 late (committed, but a joint switched at another tick or did not confirm),
// 5 busy (another swap in flight), 1 any other error (bad file, no designer node on the domain, no
// reply). With --repeat: the worst outcome.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "design_options.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/deploy/experiments/live_swap.hpp"
#include "jointnet/node/options.hpp"

namespace jointnet::cli {
namespace {

struct SwapCommand {
  deploy::LiveSwapOptions swap;
  bool quiet = false;
};

void print_attempt(const deploy::LiveSwapAttempt& a, const deploy::LiveSwapResult& r) {
  const auto& reply = a.reply;
  std::ostream& out = reply.outcome == dds::SwapOutcome::kCommitted ? std::cout : std::cerr;
  out << "jointnet swap: " << dds::to_string(reply.outcome);
  if (reply.version > 0) out << " v" << reply.version;
  if (reply.activation_tick > 0) out << " at tick " << reply.activation_tick;
  out << ": " << reply.message << "\n";
  std::cout << deploy::swap_result_line(a, r) << std::endl;  // for benchmarks and scripts
}

}  // namespace

void add_swap_command(CLI::App& app, ExitCode& exit_code) {
  auto o = std::make_shared<SwapCommand>();
  o->swap.robot = default_robot_path();
  auto* cmd = app.add_subcommand(
      "swap",
      "check new gains and swap them into the running system at an agreed tick (needs a running "
      "`jointnet designer` on the domain)");
  cmd->add_option(
         "--robot", o->swap.robot,
         "robot description (YAML naming its URDF), or chain:N (a synthetic N-joint chain)")
      ->capture_default_str()
      ->transform(robot_spec());
  auto* gains = cmd->add_option("--gains", o->swap.source.gains_file,
                                "the new gains (jointnet-gains-1 YAML)");
  auto* weights = cmd->add_option("--weights", o->swap.source.weights_file,
                                  "design the new gains from this YAML's design: section");
  auto* set = cmd->add_option("--set", o->swap.source.set,
                              "design with these weight overrides of the robot YAML's (or "
                              "--weights') design: section, e.g. Q5=2,R=1,1,1,1 (Q1..Q5 = q, qd, "
                              "theta, thetad, z diagonal blocks; R; beta; delta)");
  gains->excludes(weights)->excludes(set);
  // How the new set is designed (from the robot YAML's, --weights' or --set weights).
  for (CLI::Option* d :
       designer::add_design_options(*cmd, o->swap.source.design, "--method,--design-method"))
    d->excludes(gains);
  cmd->add_option("--bounds", o->swap.bounds,
                  "max |Kp|,|Kd|,|Kpm|,|Kdm|,|Kz| (default 2000,150,2000,10,5)");
  cmd->add_flag(
      "--no-bumpless", o->swap.no_bumpless,
      "switch without resetting the integrator (the voltage jumps; to show the difference)");
  cmd->add_flag("--force", o->swap.force,
                "apply a set that fails the closed-loop stability checks");
  cmd->add_option("--lead-ticks", o->swap.lead_ticks,
                  "activation tick = the loop's current tick + this (default: the designer's, 20)");
  cmd->add_option(
      "--activation-tick", o->swap.activation_tick,
      "activate exactly at this tick (answered once committed; the loop may not run yet)");
  cmd->add_option("--stage-timeout-ms", o->swap.stage_timeout_ms,
                  "every agent must stage within this, else abort (default: the designer's, 1000)");
  cmd->add_option("--timeout-ms", o->swap.timeout_ms, "wait this long for the designer's answer")
      ->capture_default_str();
  cmd->add_option("--discovery-timeout-ms", o->swap.discovery_timeout_ms,
                  "wait this long to discover the designer node")
      ->capture_default_str();
  cmd->add_option("--gains-out", o->swap.gains_out, "also save the new set to this gains file");
  cmd->add_option("--domain", o->swap.node.domain, "DDS domain id (default $JOINTNET_DOMAIN or 0)")
      ->check(node::domain_id_validator());
  cmd->add_option("--qos-file", o->swap.node.qos_file, "QoS profile XML");
  cmd->add_option("--profile", o->swap.node.profile,
                  "participant profile (default: jointnet_swap_client if the QoS file has it, "
                  "else jointnet_default)");
  node::add_secure_options(*cmd, o->swap.node);
  cmd->add_flag("--quiet", o->quiet, "print only the outcome");
  cmd->add_option("--repeat", o->swap.repeat,
                  "run this many swaps on one DDS participant, alternating --gains/--weights/--set "
                  "with --alternate-with (benchmarks; exit code: the worst outcome)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--alternate-with", o->swap.alternate_with, "--repeat: the second gains file");
  cmd->add_option("--interval-ms", o->swap.interval_ms, "--repeat: pause between swaps (ms)")
      ->check(CLI::Range(0, 3600000))
      ->capture_default_str();
  cmd->callback([o, &exit_code] {
    const std::int64_t start_ns = dds::monotonic_ns();
    const deploy::LiveSwapResult result = deploy::run_live_swap(
        o->swap, start_ns,
        [&](const deploy::LiveSwapAttempt& a, const deploy::LiveSwapResult& so_far) {
          if (a.index == 0 && !o->quiet)
            std::cerr << "jointnet swap: local " << so_far.check_message << "\n";
          print_attempt(a, so_far);
        });
    if (!result.refusal.empty()) std::cerr << "jointnet swap: " << result.refusal << "\n";
    exit_code = result.exit_code;
  });
}

}  // namespace jointnet::cli
