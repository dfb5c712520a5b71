// `jointnet bench delay`: the injected-delay sweep with the predicted delay margin beside the
// measured one (jointnet/deploy/experiments/delay_sweep.hpp).
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "design_options.hpp"
#include "jointnet/dds/impairment.hpp"
#include "jointnet/deploy/experiments/delay_sweep.hpp"
#include "jointnet/deploy/experiments/experiment.hpp"

namespace jointnet::cli {
namespace {

/// The options as typed, before the delay list, jitter and loss are parsed.
struct BenchDelayCommand {
  deploy::DelaySweepOptions o;
  std::string delays = "0,1,2,5,10,20ms";
  std::string jitter = "0ms";
  std::string loss = "0%";
  bool no_refine = false;
  bool no_plots = false;

  /// The sweep's options: the list parsed as parse_delay_list does, jitter and loss by the
  /// shim's own parser (units, ranges, its messages naming --jitter / --loss).
  deploy::DelaySweepOptions options() const {
    deploy::DelaySweepOptions r = o;
    r.delays_s = deploy::parse_delay_list(delays, "--delays");
    r.jitter_s =
        static_cast<double>(dds::parse_impairment("jitter=" + jitter, "--jitter").jitter_ns) * 1e-9;
    r.loss = dds::parse_impairment("loss=" + loss, "--loss").loss;
    r.refine = !no_refine;
    r.plots = !no_plots;
    return r;
  }
};

}  // namespace

void add_bench_delay_command(CLI::App& bench, ExitCode& /*exit_code*/) {
  auto* cmd = bench.add_subcommand(
      "delay",
      "injected-delay sweep: realtime step runs with the impairment shim's delay on the loop, "
      "measured step metrics and stability beside the designer's prediction and delay margin");
  auto a = std::make_shared<BenchDelayCommand>();
  a->o.robot = default_robot_path();
  a->o.amplitude_rad = deploy::kPaperAmplitudeRad;
  cmd->add_option(
         "--delays", a->delays,
         "injected loop delays, e.g. 0,1,2,5,10,20ms (a unit on the last item applies to all)")
      ->capture_default_str();
  cmd->add_option("--duration", a->o.duration_s,
                  "length of each run (s): 2 s settle, then the step")
      ->capture_default_str();
  cmd->add_option("--out", a->o.out, "output folder")->capture_default_str();
  cmd->add_option("--rt-priority", a->o.rt_priority,
                  "SCHED_FIFO priority of plant and agents (root)");
  cmd->add_option(
         "--robot", a->o.robot,
         "robot description (YAML naming its URDF), or chain:N (a synthetic N-joint chain)")
      ->capture_default_str()
      ->transform(robot_spec());
  auto* gains = cmd->add_option("--gains", a->o.gains,
                                "a gains file (default: design once, --design-method)");
  for (CLI::Option* d : designer::add_design_options(*cmd, a->o.design)) d->excludes(gains);
  cmd->add_option("--amplitude", a->o.amplitude_rad, "step size on every joint (rad)")
      ->capture_default_str();
  cmd->add_option("--domain", a->o.domain,
                  "DDS domain id (default $JOINTNET_DOMAIN, else 100 + pid % 100)");
  cmd->add_option("--jitter", a->jitter,
                  "uniform jitter added to every injected delay (e.g. 0.5ms)")
      ->capture_default_str();
  cmd->add_option("--loss", a->loss, "command loss injected with the delay (e.g. 1%)")
      ->capture_default_str();
  cmd->add_option("--seed", a->o.seed, "the shim's seed")->capture_default_str();
  cmd->add_flag(
      "--no-refine", a->no_refine,
      "do not add injected delays around the predicted margin (margin-1 .. margin+2 samples)");
  cmd->add_flag("--ideal-sensors", a->o.ideal_sensors,
                "turn every sensor model off (the loop the linear prediction models)");
  cmd->add_flag("--no-plots", a->no_plots, "skip delay_sweep.png");
  cmd->add_flag("--quiet", a->o.quiet, "print only the table");
  cmd->callback([a] {
    const deploy::DelaySweepResult r = deploy::run_delay_sweep(a->options());
    std::cout << "\n"
              << deploy::delay_sweep_markdown(r.sweep) << "\nwritten: " << r.json_path.string()
              << ", " << r.markdown_path.string()
              << (r.plot_path.empty() ? std::string() : ", " + r.plot_path.string()) << "\n";
  });
}

}  // namespace jointnet::cli
