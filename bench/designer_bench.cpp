// Designer benchmark (issue 3, section 5). Wall time (CSDP runs in a child process), medians over
// repetitions. Workloads:
//   BM_Arm/<structure>         the 4-joint CompAct arm (models/compact_arm.yaml), design only
//                              (model built once): decentralized LMI, centralized LMI, DARE
//   BM_ChainLmi/<n>            decentralized LMI on write_synthetic_chain(n), n = 2..32
//   BM_ChainDare/<n>           the DARE LQR on the same model: the in-run baseline
//   BM_Design/<method>/<n>     issue 13: the whole decentralized design (design_gains: DARE
//                              references, the start, the solve, the verification, the analysis)
//                              by method 0 = lmi, 1 = structured-h2 (auto start: the LMI up to 8
//                              joints, the per-joint LQR beyond); n = 0 is the CompAct arm, else
//                              write_synthetic_chain(n). A design that fails (the LMI is
//                              infeasible at 16 and 32 joints) is timed to its error and labelled.
// Counters: CSDP iterations, return code, attempts, decision variables; structured-H2 iterations,
// evaluations, trials refused outside the δ-disc, the final relative gradient.
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "jointnet/designer/design.hpp"
#include "jointnet/designer/errors.hpp"
#include "jointnet/designer/lmi_design.hpp"
#include "jointnet/designer/riccati.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/plant/synthetic_chain.hpp"

namespace jd = jointnet::designer;
namespace fs = std::filesystem;

namespace {

const jd::AugmentedModel& arm_model() {
  static const jd::AugmentedModel m = [] {
    const fs::path yaml = fs::path(JOINTNET_SOURCE_DIR) / "models" / "compact_arm.yaml";
    const auto robot = jointnet::plant::RobotModel::load(yaml);
    return jd::augmented_model_for(robot, jd::load_design_weights(yaml, robot.num_joints()));
  }();
  return m;
}

const jd::AugmentedModel& chain_model(int n) {
  static std::map<int, std::unique_ptr<jd::AugmentedModel>> cache;
  auto& slot = cache[n];
  if (!slot) {
    const fs::path dir = fs::temp_directory_path() / "jointnet_designer_bench";
    fs::create_directories(dir);
    const fs::path yaml = jointnet::plant::write_synthetic_chain(dir, n);
    const auto robot = jointnet::plant::RobotModel::load(yaml);
    slot = std::make_unique<jd::AugmentedModel>(
        jd::augmented_model_for(robot, jd::default_weights(n)));
  }
  return *slot;
}

void report(benchmark::State& state, const jd::LmiSolveInfo& info) {
  state.counters["csdp_iterations"] = info.iterations;
  state.counters["csdp_code"] = info.solver_code;
  state.counters["attempts"] = info.attempts;
  state.counters["decision_vars"] = info.decision_variables;
  state.counters["csdp_child_ms"] = info.csdp_ms;
}

void BM_Arm(benchmark::State& state) {
  const auto& m = arm_model();
  const int which = static_cast<int>(state.range(0));
  jd::LmiOptions o;
  o.structure = which == 0 ? jd::LmiStructure::kDecentralized : jd::LmiStructure::kCentralized;
  for (auto _ : state) {
    if (which == 2) {
      auto r = jd::solve_dare(m.A, m.B, m.Q, m.R);
      benchmark::DoNotOptimize(r.K.data());
    } else {
      auto r = jd::design_lmi(m, o);
      benchmark::DoNotOptimize(r.K.data());
      report(state, r.info);
    }
  }
  state.SetLabel(which == 0 ? "decentralized LMI" : which == 1 ? "centralized LMI" : "DARE");
}
BENCHMARK(BM_Arm)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ChainLmi(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto& m = chain_model(n);
  jd::LmiOptions o;
  o.accept_reduced_accuracy = true;  // recorded in csdp_code; verified either way
  o.timeout_s = 7200.0;
  std::string label = "solved";
  for (auto _ : state) {
    // Manual time so that a design that ends in an infeasibility certificate is timed too.
    const auto t0 = std::chrono::steady_clock::now();
    try {
      auto r = jd::design_lmi(m, o);
      benchmark::DoNotOptimize(r.K.data());
      report(state, r.info);
      label = r.info.solver_status;
    } catch (const jd::InfeasibleError& e) {
      label = std::string("INFEASIBLE: ") + e.what();
    } catch (const jd::SolverError& e) {
      label = "SOLVER ERROR (code " + std::to_string(e.code()) + "): " + e.what();
    }
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  state.SetLabel(label.substr(0, 100));
}
BENCHMARK(BM_ChainLmi)
    ->Arg(2)
    ->Arg(4)
    ->Arg(8)
    ->Arg(16)
    ->Arg(32)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();

void BM_ChainDare(benchmark::State& state) {
  const auto& m = chain_model(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    auto r = jd::solve_dare(m.A, m.B, m.Q, m.R);
    benchmark::DoNotOptimize(r.K.data());
  }
}
BENCHMARK(BM_ChainDare)
    ->Arg(2)
    ->Arg(4)
    ->Arg(8)
    ->Arg(16)
    ->Arg(32)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_Design(benchmark::State& state) {
  const bool h2 = state.range(0) == 1;
  const int n = static_cast<int>(state.range(1));
  const auto& m = n == 0 ? arm_model() : chain_model(n);
  jd::DesignOptions o;
  o.method = h2 ? jd::Method::kStructuredH2 : jd::Method::kLmi;
  o.lmi.accept_reduced_accuracy = true;  // recorded in the label; verified either way
  o.lmi.timeout_s = 7200.0;
  std::string label;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      const jd::Design d = jd::design_gains(m, jd::Structure::kDecentralized, o);
      benchmark::DoNotOptimize(d.K.data());
      state.counters["cost_ratio"] = d.analysis.h2_cost / d.analysis.lqr_h2_cost;
      state.counters["spectral_radius"] = d.analysis.spectral_radius;
      if (d.lmi) state.counters["csdp_iterations"] = d.lmi->info.iterations;
      if (d.h2) {
        state.counters["h2_iterations"] = d.h2->iterations;
        state.counters["h2_evaluations"] = d.h2->evaluations;
        state.counters["h2_refused"] = d.h2->rejected_outside_disc;
        state.counters["h2_relative_gradient"] = d.h2->relative_gradient;
        state.counters["h2_ms"] = d.h2->solve_ms;
        state.counters["stabilization_stages"] = d.stabilization_stages;
      }
      label = (h2 ? "structured-h2 from " + d.start + ", stop " + jd::to_string(d.h2->stop)
                  : d.lmi->info.solver_status);
    } catch (const jointnet::Error& e) {
      label = std::string("FAILED: ") + e.what();
    }
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  state.SetLabel(label.substr(0, 160));
}
BENCHMARK(BM_Design)
    ->ArgsProduct({{0, 1}, {0, 4, 8, 16, 32}})
    ->ArgNames({"method", "joints"})
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();

}  // namespace

BENCHMARK_MAIN();
