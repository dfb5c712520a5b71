#include "jointnet/deploy/experiments/swap.hpp"

#include <chrono>
#include <cmath>
#include <memory>

#include "jointnet/designer/swap/client.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/text.hpp"

namespace jointnet::deploy {
namespace {

using namespace std::chrono_literals;

dds::SwapRequestSample swap_request(const std::vector<double>& k, int n, const SwapSpec& swap,
                                    std::uint64_t tick) {
  dds::SwapRequestSample req;
  req.request_id = designer::new_swap_request_id();
  req.num_joints = static_cast<std::uint16_t>(n);
  req.k = k;
  req.bumpless = !swap.no_bumpless;
  req.force = swap.force;
  req.activation_tick = tick;
  req.client_start_ns = dds::monotonic_ns();
  return req;
}

}  // namespace

void validate(const SwapSpec& sw) {
  const bool has_set =
      !sw.source.gains_file.empty() || !sw.source.weights_file.empty() || !sw.source.set.empty();
  if (sw.at_s < 0.0) {
    if (has_set) throw ConfigError("--swap-gains/--swap-weights/--swap-set need --swap-at T");
    throw ConfigError("--swap-at: no swap time given");
  }
  if (!std::isfinite(sw.at_s) || sw.at_s <= 0.0)
    throw ConfigError("--swap-at " + format_number(sw.at_s) +
                      ": expected a time > 0 (s) inside the phase");
  if (!has_set)
    throw ConfigError(
        "--swap-at needs the new gains: --swap-gains FILE, --swap-weights FILE or --swap-set "
        "KEY=VALUES");
}

std::uint64_t swap_activation_tick(double at_s, double period_s) {
  const auto tick = static_cast<std::uint64_t>(std::llround(at_s / period_s));
  if (tick < 1) throw ConfigError("--swap-at " + format_number(at_s) + ": before tick 1");
  return tick;
}

std::string swap_source_text(const designer::GainSource& s, const std::string& robot_path) {
  if (!s.gains_file.empty()) return s.gains_file;
  return (s.weights_file.empty() ? robot_path : s.weights_file) +
         (s.set.empty() ? "" : " with --set " + s.set) +
         (s.design.is_default() ? "" : " by " + s.design.describe());
}

nlohmann::json swap_summary_json(const SwapSpec& sw, std::uint64_t tick, double period_s,
                                 const std::string& source, const std::vector<double>& gains,
                                 const std::vector<SwapRecord>& records) {
  nlohmann::json phases = nlohmann::json::array();
  for (const auto& r : records)
    phases.push_back({{"phase", r.phase},
                      {"version", r.version},
                      {"activation_tick", r.activation_tick},
                      {"message", r.message}});
  return {{"at_s", static_cast<double>(tick) * period_s},
          {"activation_tick", tick},
          {"bumpless", !sw.no_bumpless},
          {"forced", sw.force},
          {"source", source},
          {"gains", gains},
          {"phases", phases}};
}

ExitCode swap_exit_code(dds::SwapOutcome outcome) noexcept {
  switch (outcome) {
    case dds::SwapOutcome::kCommitted:
      return ExitCode::kOk;
    case dds::SwapOutcome::kRefused:
      return ExitCode::kSwapRefused;
    case dds::SwapOutcome::kAborted:
      return ExitCode::kSwapAborted;
    case dds::SwapOutcome::kLate:
      return ExitCode::kSwapLate;
    case dds::SwapOutcome::kBusy:
      return ExitCode::kSwapBusy;
  }
  return ExitCode::kError;
}

SwapExperimentOutcome run_swap_experiment(RunOptions run, const SwapSpec& sw) {
  validate(sw);
  const auto robot = plant::RobotModel::load(run.launch.robot);
  const int n = robot.num_joints();
  const double T = robot.sample_period_s();
  // The new set, loaded or designed now: before any DDS thread (a design forks CSDP).
  const std::vector<double> k =
      designer::flatten(designer::gain_set_for(robot, run.launch.robot, sw.source));
  const std::uint64_t tick = swap_activation_tick(sw.at_s, T);
  auto records = std::make_shared<std::vector<SwapRecord>>();
  const auto earlier = run.hooks.before_plant;
  run.hooks.before_plant = [=](PhaseContext& ctx) {
    if (earlier) earlier(ctx);
    const auto r = designer::request_swap(ctx.participant, swap_request(k, n, sw, tick), 10s, 15s);
    if (r.outcome != dds::SwapOutcome::kCommitted)
      throw SwapFailed(r.outcome, "phase " + ctx.phase.name + ": the gain swap was " +
                                      dds::to_string(r.outcome) + ": " + r.message);
    records->push_back({ctx.phase.name, r.version, r.activation_tick, r.message});
  };
  const std::string source = swap_source_text(sw.source, run.launch.robot);
  const auto annotate = run.annotate_summary;
  run.annotate_summary = [=](nlohmann::json& s) {
    if (annotate) annotate(s);
    s["swap"] = swap_summary_json(sw, tick, T, source, k, *records);
  };
  SwapExperimentOutcome out;
  out.run = run_experiment(run);
  out.swaps = *records;
  return out;
}

}  // namespace jointnet::deploy
