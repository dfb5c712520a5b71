// `jointnet design`: the decentralized LMI-LQR gains of the paper (section III) for a robot, with
// the centralized LMI and the DARE LQR as references, and the analysis report
// (jointnet/deploy/experiments/design_study.hpp).
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "design_options.hpp"
#include "jointnet/deploy/experiments/design_study.hpp"

namespace jointnet::cli {
namespace {

struct DesignCommand {
  deploy::DesignStudyOptions study;
  std::string json_out;
  std::string model_out;
  std::string gains_out;
};

void run(const DesignCommand& c) {
  const deploy::DesignStudy s = deploy::run_design_study(c.study);
  if (!c.model_out.empty()) deploy::write_json_file(c.model_out, deploy::model_json(s));
  deploy::print_design_study(std::cout, s);
  if (!c.json_out.empty()) {
    deploy::write_json_file(c.json_out, deploy::design_json(s));
    std::cout << "wrote " << c.json_out << "\n";
  }
  if (!c.model_out.empty()) std::cout << "wrote " << c.model_out << "\n";
  if (!c.gains_out.empty()) {
    designer::write_gains_yaml(c.gains_out, deploy::design_gain_set(s));
    std::cout << "wrote " << c.gains_out << "\n";
  }
}

}  // namespace

void add_design_command(CLI::App& app, ExitCode& /*exit_code*/) {
  auto* cmd = app.add_subcommand(
      "design", "design the joint gains (decentralized LMI-LQR, centralized LMI or DARE LQR)");
  auto o = std::make_shared<DesignCommand>();
  o->study.robot = default_robot_path();
  cmd->add_option("--robot", o->study.robot,
                  "robot description (YAML naming its URDF; its `design:` "
                  "section holds the weights), or chain:N (a synthetic N-joint chain)")
      ->capture_default_str()
      ->transform(robot_spec());
  cmd->add_option("--structure", o->study.structure, "decentralized | centralized-lmi | lqr")
      ->capture_default_str();
  designer::add_design_options(*cmd, o->study.design, "--method,--design-method");
  cmd->add_flag("--compare", o->study.compare,
                "also print the LMI, structured-H2 and LQR gains side by side (H2 cost, spectral "
                "radius, slowest modes, bandwidth, delay margins)");
  cmd->add_option("--json", o->json_out, "write the design report as JSON");
  cmd->add_option("--export-model", o->model_out,
                  "write the augmented, permuted model {T, A, B, Q, R, beta, delta} as JSON");
  cmd->add_option("--gains-out", o->gains_out,
                  "write the per-joint gains file (YAML) the agents load");
  cmd->add_flag(
      "--delay-margin", o->study.delay_margin,
      "also compute the delay margin (samples; ideal sensors and with the velocity estimator)");
  cmd->add_flag("--accept-near-optimal", o->study.accept_near_optimal,
                "accept a verified CSDP 'reduced accuracy' answer (code 3) instead of failing");
  cmd->callback([o] { run(*o); });
}

}  // namespace jointnet::cli
