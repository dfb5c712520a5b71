#include "jointnet/designer/design.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>

#include "jointnet/designer/delay.hpp"
#include "jointnet/designer/errors.hpp"
#include "jointnet/plant/linearization.hpp"

namespace jointnet::designer {

std::string to_string(Structure s) {
  switch (s) {
    case Structure::kDecentralized:
      return "decentralized";
    case Structure::kCentralizedLmi:
      return "centralized-lmi";
    case Structure::kLqr:
      return "lqr";
  }
  return "?";
}

Structure parse_structure(const std::string& text) {
  if (text == "decentralized") return Structure::kDecentralized;
  if (text == "centralized-lmi") return Structure::kCentralizedLmi;
  if (text == "lqr") return Structure::kLqr;
  throw ConfigError("--structure: expected decentralized, centralized-lmi or lqr, got '" + text +
                    "'");
}

std::string to_string(Method m) { return m == Method::kLmi ? "lmi" : "structured-h2"; }

Method parse_method(const std::string& text, const std::string& option) {
  if (text == "lmi") return Method::kLmi;
  if (text == "structured-h2") return Method::kStructuredH2;
  throw ConfigError(option + ": expected lmi or structured-h2, got '" + text + "'");
}

std::string to_string(H2Start s) {
  switch (s) {
    case H2Start::kAuto:
      return "auto";
    case H2Start::kLmi:
      return "lmi";
    case H2Start::kPerJointLqr:
      return "per-joint-lqr";
  }
  return "?";
}

H2Start parse_h2_start(const std::string& text, const std::string& option) {
  if (text == "auto") return H2Start::kAuto;
  if (text == "lmi") return H2Start::kLmi;
  if (text == "per-joint-lqr") return H2Start::kPerJointLqr;
  throw ConfigError(option + ": expected auto, lmi or per-joint-lqr, got '" + text + "'");
}

H2Problem structured_h2_problem(const AugmentedModel& model, bool link_velocity) {
  const int n = model.num_joints, N = model.num_states();
  H2Problem p;
  p.A = model.A;
  p.B = model.B;
  p.C = Eigen::MatrixXd::Identity(N, N);
  p.Q = model.Q;
  p.R = model.R;
  p.W = model.beta * Eigen::MatrixXd::Identity(N, N);
  p.delta = model.delta;
  p.mask = Eigen::MatrixXd::Zero(n, N);
  for (int i = 0; i < n; ++i) {
    p.mask.block(i, per_joint_index(i, 0), 1, kStatesPerJoint).setOnes();
    if (!link_velocity) p.mask(i, per_joint_index(i, 1)) = 0.0;
  }
  return p;
}

namespace {

/// The loop the agents see (ideal sensors, or with the estimator) and C_m, the map from its state
/// to the measurements [q, q̇, θ, θ̇, z] per joint.
std::pair<DelayLoop, Eigen::MatrixXd> measured_loop(const AugmentedModel& model,
                                                    const std::vector<double>& b,
                                                    const std::vector<double>& a) {
  const int n = model.num_joints, N = model.num_states();
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(n, N);
  if (b.empty() && a.empty())
    return {ideal_sensor_loop(model, zero), Eigen::MatrixXd::Identity(N, N)};
  DelayLoop l = velocity_filter_loop(model, zero, b, a);
  Eigen::MatrixXd Cm(N, l.A.rows());
  for (int c = 0; c < kStatesPerJoint; ++c) {  // row i of K·C_m is row per_joint_index(i, c)
    Eigen::MatrixXd unit = zero;
    for (int i = 0; i < n; ++i) unit(i, per_joint_index(i, c)) = 1.0;
    const Eigen::MatrixXd rows = velocity_filter_loop(model, unit, b, a).K;
    for (int i = 0; i < n; ++i) Cm.row(per_joint_index(i, c)) = rows.row(i);
  }
  return {l, Cm};
}

}  // namespace

H2Problem structured_h2_problem(const AugmentedModel& model, bool link_velocity, int delay,
                                const std::vector<double>& b, const std::vector<double>& a) {
  if (delay < 0 || delay > 200)
    throw ConfigError("--design-delay: expected 0..200 samples, got " + std::to_string(delay));
  H2Problem p = structured_h2_problem(model, link_velocity);
  if (delay == 0 && b.empty() && a.empty()) return p;
  const auto [loop, Cm] = measured_loop(model, b, a);
  const int n = model.num_joints, N = model.num_states();
  const int S0 = static_cast<int>(loop.A.rows()), S = S0 + n * delay;
  p.A = Eigen::MatrixXd::Zero(S, S);
  p.A.topLeftCorner(S0, S0) = loop.A;
  p.B = Eigen::MatrixXd::Zero(S, n);
  if (delay == 0) {
    p.B.topRows(S0) = loop.B;
  } else {
    p.A.block(0, S0 + n * (delay - 1), S0, n) = loop.B;  // the plant is driven by w_D
    for (int j = 1; j < delay; ++j) p.A.block(S0 + n * j, S0 + n * (j - 1), n, n).setIdentity();
    p.B.middleRows(S0, n).setIdentity();  // w_1(k+1) = u(k)
  }
  p.C = Eigen::MatrixXd::Zero(N, S);
  p.C.leftCols(S0) = Cm;
  p.Q = Eigen::MatrixXd::Zero(S, S);
  p.Q.topLeftCorner(N, N) = model.Q;
  p.W = Eigen::MatrixXd::Zero(S, S);
  p.W.topLeftCorner(N, N) = model.beta * Eigen::MatrixXd::Identity(N, N);
  return p;
}

Eigen::MatrixXd per_joint_lqr(const AugmentedModel& model, double radius) {
  if (!(radius > 0.0 && radius <= 1.0))
    throw ConfigError("per_joint_lqr: radius must be in (0, 1], got " + std::to_string(radius));
  const int n = model.num_joints, m = kStatesPerJoint;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, model.num_states());
  for (int i = 0; i < n; ++i) {
    const int o = per_joint_index(i, 0);
    const DareResult r =
        solve_dare(model.A.block(o, o, m, m) / radius, model.B.block(o, i, m, 1) / radius,
                   model.Q.block(o, o, m, m), model.R.block(i, i, 1, 1));
    K.block(i, o, 1, m) = r.K;
  }
  return K;
}

namespace {

/// A block-diagonal start for structured-H2 without the LMI.
struct DecentralizedStart {
  Eigen::MatrixXd K;  ///< masked
  std::string name;
  double rho = 0.0;   ///< its spectral radius on the designed loop
  std::string tried;  ///< every candidate with its radius (for the error message)
};

/// The starts tried where the LMI gives none, all on the structure (masked): the per-joint LQR
/// (each joint's own DARE, the coupling ignored), the same with a prescribed degree of stability
/// (each joint's roots inside radius 0.999 .. 0.98, a margin against the coupling), and the
/// block-diagonal part of the centralized LQR, and the per-joint LQR and the block-diagonal LQR
/// with their integrator gains scaled by 0.3, 0.1, 0.03 (low-gain integral action). Returns the
/// per-joint LQR if it is inside the δ-disc (the documented start), else of the others inside the
/// one of least H2 cost; if none is, the one of least spectral radius (for stabilize_structured).
template <class Radius>
DecentralizedStart decentralized_start(const AugmentedModel& model, const H2Problem& problem,
                                       const Eigen::MatrixXd& lqr_K, const Radius& radius_of) {
  std::vector<std::pair<std::string, Eigen::MatrixXd>> candidates;
  candidates.emplace_back("per-joint lqr", per_joint_lqr(model));
  for (const double r : {0.999, 0.995, 0.99, 0.98}) {
    std::ostringstream name;
    name << "per-joint lqr with roots inside " << r;
    try {
      candidates.emplace_back(name.str(), per_joint_lqr(model, r));
    } catch (const jointnet::Error&) {
      // a joint's block not stabilizable at this radius: not a candidate
    }
  }
  candidates.emplace_back("block-diagonal part of the centralized lqr", lqr_K);
  // Low-gain integral action: the integrator gains Kz scaled down. On the 32-joint chain every
  // start above leaves a slow (≈ 0.9 Hz) oscillation of the coupled integrators outside the disc
  // (spectral radius 1.00001-1.00018); the per-joint LQR with Kz × 0.1 puts it at 0.99992.
  for (const std::size_t base : {std::size_t{0}, candidates.size() - 1}) {
    for (const double f : {0.3, 0.1, 0.03}) {
      Eigen::MatrixXd K = candidates[base].second;
      for (int i = 0; i < model.num_joints; ++i) K(i, per_joint_index(i, 4)) *= f;
      std::ostringstream name;
      name << candidates[base].first << " with Kz x " << f;
      candidates.emplace_back(name.str(), std::move(K));
    }
  }
  DecentralizedStart best, closest;
  double best_cost = std::numeric_limits<double>::infinity();
  closest.rho = std::numeric_limits<double>::infinity();
  std::ostringstream tried;
  for (auto& [name, K] : candidates) {
    const Eigen::MatrixXd Km = K.cwiseProduct(problem.mask);
    const double rho = radius_of(Km);
    tried << (tried.tellp() > 0 ? ", " : "") << name << " " << rho;
    if (rho < closest.rho) closest = {Km, name, rho, {}};
    if (!(rho < model.delta)) continue;
    if (&name == &candidates.front().first) return {Km, name, rho, tried.str()};
    double cost = std::numeric_limits<double>::infinity();
    try {
      cost = evaluate_h2(problem, Km, false).cost;
    } catch (const jointnet::Error&) {
      continue;  // too close to the unit circle for the Lyapunov solve: not a start
    }
    if (cost < best_cost) {
      best_cost = cost;
      best = {Km, name, rho, {}};
    }
  }
  DecentralizedStart out = std::isfinite(best_cost) ? best : closest;
  out.tried = tried.str();
  return out;
}

/// The structured-H2 design: the start (the LMI gain if it solves, else the per-joint LQR), then
/// the minimization; d already has the DARE references.
void design_structured_h2(const AugmentedModel& model, const DesignOptions& o, Design& d) {
  const H2Problem problem =
      structured_h2_problem(model, o.link_velocity, o.design_delay, o.estimator_b, o.estimator_a);
  const auto inside = [&](const Eigen::MatrixXd& K) {
    Eigen::EigenSolver<Eigen::MatrixXd> es(problem.A - problem.B * K * problem.C, false);
    return es.eigenvalues().cwiseAbs().maxCoeff();
  };
  Eigen::MatrixXd K0;
  const bool try_lmi = o.h2_start == H2Start::kLmi ||
                       (o.h2_start == H2Start::kAuto && model.num_joints <= kLmiStartMaxJoints);
  if (!try_lmi) {
    d.start = "per-joint lqr";
    d.start_note = o.h2_start == H2Start::kAuto ? "--h2-start auto: no LMI solve above " +
                                                      std::to_string(kLmiStartMaxJoints) + " joints"
                                                : "--h2-start per-joint-lqr";
  } else {
    try {
      LmiOptions lmi = o.lmi;
      lmi.structure = LmiStructure::kDecentralized;
      d.lmi = design_lmi(model, lmi);
      K0 = d.lmi->K.cwiseProduct(problem.mask);
      d.start = "lmi";
    } catch (const jointnet::Error& e) {
      d.lmi.reset();
      d.start = "per-joint lqr";
      d.start_note = e.what();
    }
  }
  if (K0.size() != 0 && !(inside(K0) < model.delta)) {
    d.start = "per-joint lqr";
    d.start_note =
        "the LMI gain leaves the delta-disc of the designed loop (Kd = 0, delay or "
        "estimator)";
    K0.resize(0, 0);
  }
  if (K0.size() == 0) {
    const DecentralizedStart s = decentralized_start(model, problem, d.lqr.K, inside);
    K0 = s.K;
    d.start = s.name;
    if (!(s.rho < model.delta)) {
      try {
        K0 = stabilize_structured(problem, K0, o.h2, d.stabilization_stages,
                                  d.stabilization_iterations);
      } catch (const InfeasibleError& e) {
        std::ostringstream os;
        os << "structured-h2: no start inside the delta-disc = " << model.delta << ": "
           << d.start_note << (d.start_note.empty() ? "" : "; ")
           << "the block-diagonal starts give " << s.tried << "; from the " << s.name << ", "
           << e.what();
        throw InfeasibleError(os.str());
      }
      std::ostringstream os;
      os << s.name << " (spectral radius " << s.rho << "), stabilized in " << d.stabilization_stages
         << " continuation stage(s), " << d.stabilization_iterations << " iterations";
      d.start = os.str();
    }
  }
  d.h2 = minimize_structured_h2(problem, K0, o.h2);
  d.K = d.h2->K;
  d.designed_loop_cost = d.h2->cost;
}

}  // namespace

void check_design_options(const DesignOptions& o) {
  if (o.design_delay < 0 || o.design_delay > 200)
    throw ConfigError("--design-delay: expected 0..200 samples, got " +
                      std::to_string(o.design_delay));
  if ((o.design_delay != 0 || !o.estimator_b.empty()) && o.method != Method::kStructuredH2)
    throw ConfigError(
        "--design-delay / --design-with-estimator need --method structured-h2: the LMI of eq. (14) "
        "is state feedback on x, and the delayed commands or filter states are not measured");
  if (!o.link_velocity && o.method != Method::kStructuredH2)
    throw ConfigError(
        "--no-link-velocity (Kd = 0) needs --method structured-h2: with the LMI, "
        "K = Y P^-1 with a zero entry is not a convex constraint on (P, Y)");
}

Design design_gains(const AugmentedModel& model, Structure structure, LmiOptions options) {
  DesignOptions o;
  o.lmi = std::move(options);
  return design_gains(model, structure, o);
}

Design design_gains(const AugmentedModel& model, Structure structure, const DesignOptions& o) {
  if (o.method == Method::kStructuredH2 && structure != Structure::kDecentralized)
    throw ConfigError("--method structured-h2 designs decentralized gains; --structure " +
                      to_string(structure) +
                      " has no structure to optimize over (its optimum is "
                      "the LQR)");
  check_design_options(o);
  LmiOptions options = o.lmi;
  check_controllable(model);
  Design d;
  d.structure = structure;
  d.method = o.method;
  const auto t0 = std::chrono::steady_clock::now();
  d.lqr = solve_dare(model.A, model.B, model.Q, model.R);
  if (model.delta == 1.0) {
    d.lqr_delta = d.lqr;
  } else {
    try {
      d.lqr_delta = solve_dare(model.A / model.delta, model.B / model.delta, model.Q, model.R);
    } catch (const jointnet::Error&) {
      // A small δ makes (A/δ, B/δ) strongly unstable and this reference may not be computable;
      // the LMI solve below then reports on its own whether the design is feasible.
      d.lqr_delta = DareResult{};
    }
  }
  d.lqr_solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (structure == Structure::kLqr) {
    d.K = d.lqr.K;
  } else {
    options.structure = structure == Structure::kDecentralized ? LmiStructure::kDecentralized
                                                               : LmiStructure::kCentralized;
    if (options.state_scaling.size() == 0 || !(options.objective_scale > 0.0)) {
      const int N = model.num_states();
      const Eigen::MatrixXd Pc = solve_discrete_lyapunov(
          model.A - model.B * d.lqr.K, model.beta * Eigen::MatrixXd::Identity(N, N));
      if (options.state_scaling.size() == 0) {
        options.state_scaling = Pc.diagonal().cwiseMax(1e-300).cwiseSqrt();
      }
      if (!(options.objective_scale > 0.0)) {
        options.objective_scale =
            (model.Q * Pc).trace() + (model.R * d.lqr.K * Pc * d.lqr.K.transpose()).trace();
      }
    }
    if (o.method == Method::kStructuredH2) {
      DesignOptions with_scaling = o;
      with_scaling.lmi = options;
      design_structured_h2(model, with_scaling, d);
    } else {
      d.lmi = design_lmi(model, options);
      d.K = d.lmi->K;
    }
  }
  d.analysis = analyze(model, d.K, d.lqr.K);
  return d;
}

AugmentedModel augmented_model_for(const plant::RobotModel& robot, const DesignWeights& weights) {
  const plant::LinearizedPlant lin = plant::linearize_at_home(robot, robot.sample_period_s());
  return augment(lin.discrete.F, lin.discrete.H, weights, lin.discrete.period_s);
}

}  // namespace jointnet::designer
