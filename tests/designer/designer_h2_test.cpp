// Structured-optimal H2 gains (issue 13): the gradient against finite differences, the optimum
// stable, inside the δ-disc and not worse than its start, the block-diagonal-LQR fixed point, the
// paper's arm (price of decentralization), Kd = 0, the design choice of every command, the
// block-diagonal starts of the long chains, and the bad inputs.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <random>
#include <utility>

#include "jointnet/designer/analysis.hpp"
#include "jointnet/designer/delay.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/errors.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/designer/riccati.hpp"
#include "jointnet/designer/structured_h2.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/plant/sensors.hpp"
#include "jointnet/plant/synthetic_chain.hpp"

namespace jd = jointnet::designer;

namespace {

const std::filesystem::path kArm =
    std::filesystem::path(JOINTNET_SOURCE_DIR) / "models" / "compact_arm.yaml";

const jd::AugmentedModel& arm_model() {
  static const jd::AugmentedModel m = [] {
    const auto robot = jointnet::plant::RobotModel::load(kArm);
    return jd::augmented_model_for(robot, jd::load_design_weights(kArm, robot.num_joints()));
  }();
  return m;
}

Eigen::MatrixXd random_matrix(int r, int c, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d(0.0, 1.0);
  Eigen::MatrixXd m(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) m(i, j) = d(gen);
  return m;
}

}  // namespace

TEST(StructuredH2, GramiansFromOneSchurFormSolveBothEquations) {
  Eigen::MatrixXd A = random_matrix(9, 9, 3);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  A *= 0.97 / es.eigenvalues().cwiseAbs().maxCoeff();
  const Eigen::MatrixXd G = random_matrix(9, 9, 4), H = random_matrix(9, 3, 5);
  const Eigen::MatrixXd Wc = G * G.transpose(), Wo = H * H.transpose();
  const jd::LyapunovPair g = jd::solve_closed_loop_gramians(A, Wc, Wo);
  EXPECT_LT((g.P - A * g.P * A.transpose() - Wc).norm() / g.P.norm(), 1e-12);
  EXPECT_LT((g.L - A.transpose() * g.L * A - Wo).norm() / g.L.norm(), 1e-12);
  EXPECT_NEAR(g.spectral_radius, 0.97, 1e-9);
  EXPECT_LT((g.P - jd::solve_discrete_lyapunov(A, Wc)).norm() / g.P.norm(), 1e-12);
}

TEST(StructuredH2, CostEqualsTheAnalysisH2Cost) {
  const auto& m = arm_model();
  const jd::Design d = jd::design_gains(m, jd::Structure::kDecentralized);
  const jd::H2Problem p = jd::structured_h2_problem(m);
  const jd::H2Evaluation e = jd::evaluate_h2(p, d.K);
  EXPECT_NEAR(e.cost / jd::h2_cost(m, d.K), 1.0, 1e-9);
  EXPECT_LT(e.lyapunov_residual, 1e-8);
}

// ∇J from the two Lyapunov equations against central differences, entry by entry, on the arm
// at the LMI gain (ill-conditioned: time constants from ms to s) and on a random system with
// output feedback.
TEST(StructuredH2, GradientEqualsFiniteDifferences) {
  const auto& m = arm_model();
  const jd::Design d = jd::design_gains(m, jd::Structure::kDecentralized);
  const jd::H2Problem p = jd::structured_h2_problem(m);
  const jd::H2Evaluation e = jd::evaluate_h2(p, d.K);
  int checked = 0;
  for (int i = 0; i < m.num_joints; ++i) {
    for (int c = 0; c < 5; ++c) {
      const int j = jd::per_joint_index(i, c);
      const double h = 1e-4 * std::max(std::abs(d.K(i, j)), 1e-3);
      Eigen::MatrixXd Kp = d.K, Km = d.K;
      Kp(i, j) += h;
      Km(i, j) -= h;
      const double fd =
          (jd::evaluate_h2(p, Kp, false).cost - jd::evaluate_h2(p, Km, false).cost) / (2 * h);
      EXPECT_NEAR(e.gradient(i, j), fd, 1e-5 * std::abs(fd) + 1e-7 * e.cost / std::abs(d.K(i, j)))
          << "joint " << i + 1 << " gain " << c;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 20);
  // Off the structure the gradient is masked to zero.
  EXPECT_EQ(e.gradient(0, jd::per_joint_index(1, 0)), 0.0);

  // Output feedback y = C s on a random stable system, every entry free.
  jd::H2Problem q;
  q.A = random_matrix(6, 6, 11);
  Eigen::EigenSolver<Eigen::MatrixXd> es(q.A, false);
  q.A *= 0.9 / es.eigenvalues().cwiseAbs().maxCoeff();
  q.B = random_matrix(6, 2, 12);
  q.C = random_matrix(3, 6, 13);
  q.Q = Eigen::MatrixXd::Identity(6, 6);
  q.R = Eigen::MatrixXd::Identity(2, 2) * 0.5;
  q.W = Eigen::MatrixXd::Identity(6, 6) * 0.01;
  q.mask = Eigen::MatrixXd::Ones(2, 3);
  const Eigen::MatrixXd K = random_matrix(2, 3, 14) * 0.01;
  const jd::H2Evaluation eq = jd::evaluate_h2(q, K);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 3; ++j) {
      Eigen::MatrixXd Kp = K, Km = K;
      Kp(i, j) += 1e-6;
      Km(i, j) -= 1e-6;
      const double fd =
          (jd::evaluate_h2(q, Kp, false).cost - jd::evaluate_h2(q, Km, false).cost) / 2e-6;
      EXPECT_NEAR(eq.gradient(i, j), fd, 1e-6 * std::max(1.0, std::abs(fd)));
    }
  }
}

TEST(StructuredH2, ArmOptimumIsStableInsideTheDiscAndBetterThanItsStart) {
  const auto& m = arm_model();
  jd::DesignOptions o;
  o.method = jd::Method::kStructuredH2;
  const jd::Design d = jd::design_gains(m, jd::Structure::kDecentralized, o);
  ASSERT_TRUE(d.h2.has_value());
  const auto& r = *d.h2;
  std::cout << "structured-h2 on the arm: J " << r.start_cost << " -> " << r.cost << " (LQR "
            << d.analysis.lqr_h2_cost << ", ratio " << d.analysis.cost_ratio << "), "
            << r.iterations << " iterations, " << r.evaluations << " evaluations, "
            << r.rejected_outside_disc << " refused, stop: " << jd::to_string(r.stop)
            << ", relative gradient " << r.relative_gradient << ", " << r.solve_ms << " ms\n";
  EXPECT_EQ(d.start, "lmi");
  EXPECT_LE(r.cost, r.start_cost);
  EXPECT_LT(r.spectral_radius, m.delta);
  EXPECT_LT(jd::spectral_radius(m, d.K), m.delta);
  EXPECT_NEAR(d.analysis.h2_cost, r.cost, 1e-9 * r.cost);
  // Block diagonal: nothing off each joint's five states.
  for (int i = 0; i < m.num_joints; ++i)
    for (int j = 0; j < m.num_states(); ++j) {
      if (j / 5 != i) {
        EXPECT_EQ(d.K(i, j), 0.0);
      }
    }
  EXPECT_EQ(r.stop, jd::H2Stop::kGradient);
  EXPECT_LE(d.analysis.cost_ratio, 1.10);
}

namespace {

/// The arm with every coupling between joints removed (A, B and Q block diagonal in per-joint
/// order): its centralized LQR is block diagonal, so it is the structured optimum.
jd::AugmentedModel decoupled_arm() {
  jd::AugmentedModel m = arm_model();
  const int n = m.num_joints;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      m.A.block(5 * i, 5 * j, 5, 5).setZero();
      m.A_minus_I.block(5 * i, 5 * j, 5, 5).setZero();
      m.Q.block(5 * i, 5 * j, 5, 5).setZero();
      m.B.block(5 * i, j, 5, 1).setZero();
      m.Br.block(5 * i, j, 5, 1).setZero();
      m.R(i, j) = 0.0;
    }
  return m;
}

}  // namespace

// On a system whose centralized LQR is already block diagonal, structured-H2 returns that LQR:
// from the LMI gain (exact here up to the solver's tolerance: with no coupling a block-diagonal
// P is no restriction) and from the LQR gain scaled by 0.6 and by 1.8 (costlier gains).
TEST(StructuredH2, ReturnsTheLqrWhenTheLqrIsBlockDiagonal) {
  const jd::AugmentedModel m = decoupled_arm();
  jd::DesignOptions o;
  o.method = jd::Method::kStructuredH2;
  const jd::Design d = jd::design_gains(m, jd::Structure::kDecentralized, o);
  ASSERT_TRUE(d.h2.has_value());
  const Eigen::MatrixXd& Kl = d.lqr.K;
  double off = 0.0;  // the LQR is block diagonal (to rounding)
  for (int i = 0; i < m.num_joints; ++i)
    for (int j = 0; j < m.num_states(); ++j)
      if (j / 5 != i) off = std::max(off, std::abs(Kl(i, j)));
  EXPECT_LT(off, 1e-9 * Kl.norm());
  EXPECT_EQ(d.h2->stop, jd::H2Stop::kGradient);
  EXPECT_NEAR(d.analysis.cost_ratio, 1.0, 1e-7);
  EXPECT_LT((d.K - Kl).norm() / Kl.norm(), 1e-3);
  EXPECT_LT((jd::per_joint_lqr(m) - Kl).norm() / Kl.norm(), 1e-8);
  const jd::H2Problem p = jd::structured_h2_problem(m);
  const double lqr = jd::h2_cost(m, Kl);
  for (const double scale : {0.6, 1.8}) {
    const Eigen::MatrixXd K0 = scale * Kl.cwiseProduct(p.mask);
    const jd::StructuredH2Result r = jd::minimize_structured_h2(p, K0);
    EXPECT_GT(r.start_cost / lqr, 1.01) << "scale " << scale;
    EXPECT_EQ(r.stop, jd::H2Stop::kGradient) << "scale " << scale;
    EXPECT_NEAR(r.cost / lqr, 1.0, 1e-7) << "scale " << scale;
    EXPECT_LT((r.K - Kl).norm() / Kl.norm(), 1e-3) << "scale " << scale << "\n"
                                                   << r.K << "\nLQR\n"
                                                   << Kl;
  }
}

// From the per-joint LQR start (the one used where the LMI is infeasible) the arm reaches the
// same optimum as from the LMI start.
TEST(StructuredH2, PerJointLqrStartReachesTheSameCost) {
  const auto& m = arm_model();
  const jd::H2Problem p = jd::structured_h2_problem(m);
  const Eigen::MatrixXd K0 = jd::per_joint_lqr(m);
  ASSERT_LT(jd::spectral_radius(m, K0), m.delta);
  const jd::StructuredH2Result r = jd::minimize_structured_h2(p, K0);
  const double lqr = jd::h2_cost(m, jd::solve_dare(m.A, m.B, m.Q, m.R).K);
  std::cout << "from the per-joint LQR: J " << r.start_cost << " -> " << r.cost << " (ratio "
            << r.cost / lqr << "), " << r.iterations << " iterations, stop "
            << jd::to_string(r.stop) << "\n";
  EXPECT_LE(r.cost, r.start_cost);
  EXPECT_EQ(r.stop, jd::H2Stop::kGradient);
  EXPECT_LE(r.cost / lqr, 1.10);
}

// Kd = 0: four gains per joint, the fifth exactly zero, cost between the 5-gain optimum and
// the LMI.
TEST(StructuredH2, WithoutLinkVelocityKdIsZero) {
  const auto& m = arm_model();
  jd::DesignOptions o;
  o.method = jd::Method::kStructuredH2;
  o.link_velocity = false;
  const jd::Design d = jd::design_gains(m, jd::Structure::kDecentralized, o);
  jd::DesignOptions full;
  full.method = jd::Method::kStructuredH2;
  const jd::Design f = jd::design_gains(m, jd::Structure::kDecentralized, full);
  std::cout << "Kd = 0: J " << d.analysis.h2_cost << " (ratio " << d.analysis.cost_ratio
            << ", start " << d.start << ") vs 5 gains " << f.analysis.h2_cost << "\n";
  for (int i = 0; i < m.num_joints; ++i) EXPECT_EQ(d.K(i, jd::per_joint_index(i, 1)), 0.0);
  EXPECT_GE(d.analysis.h2_cost, f.analysis.h2_cost * (1 - 1e-6));
  EXPECT_LT(d.analysis.spectral_radius, m.delta);
}

TEST(StructuredH2, BadOptionsAreConfigErrors) {
  const auto& m = arm_model();
  EXPECT_THROW(jd::parse_method("h2"), jd::ConfigError);
  try {
    jd::parse_method("sdp", "--design-method");
    FAIL();
  } catch (const jd::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--design-method"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'sdp'"), std::string::npos);
  }
  jd::DesignOptions o;
  o.method = jd::Method::kStructuredH2;
  EXPECT_THROW(jd::design_gains(m, jd::Structure::kLqr, o), jd::ConfigError);
  jd::DesignOptions kd;
  kd.link_velocity = false;  // with the LMI
  EXPECT_THROW(jd::design_gains(m, jd::Structure::kDecentralized, kd), jd::ConfigError);
  const jd::H2Problem p = jd::structured_h2_problem(m);
  Eigen::MatrixXd off = jd::per_joint_lqr(m);
  off(0, 7) = 1.0;  // joint 1 on joint 2's state
  EXPECT_THROW(jd::minimize_structured_h2(p, off), jd::ConfigError);
  EXPECT_THROW(jd::minimize_structured_h2(p, Eigen::MatrixXd::Zero(m.num_joints, m.num_states())),
               jd::ConfigError);  // open loop: not inside the delta-disc
  jd::StructuredH2Options bad;
  bad.gradient_tol = 0.0;
  EXPECT_THROW(jd::minimize_structured_h2(p, jd::per_joint_lqr(m), bad), jd::ConfigError);
}

// --design-delay 5: the gain is designed for the loop with 5 samples of command delay; that
// loop is inside the delta-disc, and the delay margin predicted from the frequency response
// equals the brute force (largest stable delay) and covers the design delay.
TEST(StructuredH2, DelayAwareDesignMarginEqualsBruteForce) {
  const auto& m = arm_model();
  jd::DesignOptions o;
  o.method = jd::Method::kStructuredH2;
  o.design_delay = 5;
  // The optimizer's time limit is wall time (60 s by default); this design takes 1-3 s, but a
  // starved test process (a niced containerized run beside a build took 63 s) must still reach
  // the gradient stop this test is about: 240 s, still below ctest's 300 s timeout.
  o.h2.time_limit_s = 240.0;
  const jd::Design d = jd::design_gains(m, jd::Structure::kDecentralized, o);
  ASSERT_TRUE(d.h2.has_value());
  EXPECT_EQ(d.h2->stop, jd::H2Stop::kGradient);
  EXPECT_LE(d.h2->cost, d.h2->start_cost);
  const jd::DelayLoop loop = jd::ideal_sensor_loop(m, d.K);
  EXPECT_LT(jd::delayed_spectral_radius(loop, 5), m.delta);
  const jd::DelayMargin margin = jd::delay_margin(loop);
  std::cout << "designed for 5 samples: J " << d.h2->cost << ", margin " << margin.margin_samples
            << " (d* " << margin.critical_delay_samples << ")\n";
  ASSERT_GE(margin.margin_samples, 5);
  ASSERT_LT(margin.margin_samples, 500);
  EXPECT_EQ(jd::delay_margin_brute_force(loop, margin.margin_samples + 1), margin.margin_samples);
  jd::DesignOptions lmi;
  lmi.design_delay = 5;  // the LMI cannot design for a delay
  EXPECT_THROW(jd::design_gains(m, jd::Structure::kDecentralized, lmi), jd::ConfigError);
  o.design_delay = -1;
  EXPECT_THROW(jd::design_gains(m, jd::Structure::kDecentralized, o), jd::ConfigError);
}

// The design choice every command takes (DesignChoice, gain_source.hpp) designs exactly what
// design_gains designs with the same options; the estimator's coefficients are the robot's
// velocity estimator's; a gains file with design options and the options that need
// structured-h2 with the LMI are refused, naming the option.
TEST(StructuredH2, DesignChoiceReachesTheDesign) {
  const auto robot = jointnet::plant::RobotModel::load(kArm);
  jd::DesignChoice c;
  c.method = jd::Method::kStructuredH2;
  c.delay_samples = 2;
  c.with_estimator = true;
  const jd::DesignOptions o = jd::design_options_for(robot, c);
  EXPECT_EQ(o.design_delay, 2);
  const auto& sp = robot.sensors();
  const jointnet::plant::ButterworthDifferentiator bw(
      sp.velocity_filter_order, sp.velocity_filter_cutoff_hz, robot.sample_period_s());
  EXPECT_EQ(o.estimator_b, bw.b());
  EXPECT_EQ(o.estimator_a, bw.a());
  const jd::Design d = jd::design_gains(arm_model(), jd::Structure::kDecentralized, o);
  const jd::GainSet g = jd::gain_set_for(robot, kArm.string(), {"", "", "", c});
  EXPECT_EQ(jd::gains_to_matrix(g), d.K);
  EXPECT_EQ(c.describe(), "structured-h2, 2 samples of command delay, the velocity estimator");
  EXPECT_FALSE(c.is_default());
  EXPECT_TRUE(jd::DesignChoice{}.is_default());

  const auto message = [&](const jd::DesignChoice& bad, const jd::GainSource& src) {
    try {
      (void)jd::gain_set_for(robot, kArm.string(), src);
    } catch (const jd::ConfigError& e) {
      EXPECT_THROW(jd::check_design_choice(bad), jd::ConfigError);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  jd::DesignChoice lmi_delay;
  lmi_delay.delay_samples = 1;
  EXPECT_NE(message(lmi_delay, {"", "", "", lmi_delay}).find("--design-delay"), std::string::npos);
  jd::DesignChoice lmi_kd;
  lmi_kd.link_velocity = false;
  EXPECT_NE(message(lmi_kd, {"", "", "", lmi_kd}).find("--no-link-velocity"), std::string::npos);
  jd::DesignChoice far = c;
  far.delay_samples = 201;
  EXPECT_NE(message(far, {"", "", "", far}).find("expected 0..200 samples, got 201"),
            std::string::npos);
  EXPECT_THROW((void)jd::gain_set_for(robot, kArm.string(), {"some.yaml", "", "", c}),
               jd::ConfigError);
  EXPECT_NO_THROW(jd::check_design_choice(c));
}

// Where the per-joint LQR start is outside the δ-disc (the 16- and 32-joint synthetic chains:
// the coupled integrators' slow oscillation at spectral radius 1.0002), structured-H2 finds
// another block-diagonal start inside it (the block-diagonal LQR, low-gain integral action) and
// returns a stable decentralized gain, never worse than that start. BFGS is cut to 1 s here (the
// full design is in bench/designer_bench.cpp, BM_Design). Also: per_joint_lqr(model, r) puts
// each joint's own closed loop inside radius r.
TEST(StructuredH2, LongChainsGetAStableDecentralizedStart) {
  for (const int n : {16, 32}) {
    SCOPED_TRACE("chain:" + std::to_string(n));
    const auto yaml = jointnet::plant::resolve_robot_spec("chain:" + std::to_string(n));
    const auto robot = jointnet::plant::RobotModel::load(yaml);
    const auto m = jd::augmented_model_for(robot, jd::default_weights(n));
    ASSERT_GE(jd::spectral_radius(m, jd::per_joint_lqr(m)), m.delta);
    jd::DesignOptions o;
    o.method = jd::Method::kStructuredH2;
    o.h2.time_limit_s = 1.0;
    const jd::Design d = jd::design_gains(m, jd::Structure::kDecentralized, o);
    std::cout << "chain:" << n << ": start " << d.start << ", J " << d.h2->start_cost << " -> "
              << d.h2->cost << ", ratio " << d.analysis.cost_ratio << ", radius "
              << d.analysis.spectral_radius << "\n";
    EXPECT_NE(d.start.rfind("per-joint lqr (", 0), 0u);  // not the unstable per-joint LQR
    EXPECT_EQ(d.stabilization_stages, 0);
    EXPECT_LT(d.analysis.spectral_radius, m.delta);
    EXPECT_LE(d.h2->cost, d.h2->start_cost);
    int off_structure = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m.num_states(); ++j)
        off_structure += j / jd::kStatesPerJoint != i && d.K(i, j) != 0.0;
    EXPECT_EQ(off_structure, 0);
  }
  const auto& arm = arm_model();
  const Eigen::MatrixXd K = jd::per_joint_lqr(arm, 0.99);
  for (int i = 0; i < arm.num_joints; ++i) {
    const int o = jd::per_joint_index(i, 0);
    const Eigen::MatrixXd Acl =
        arm.A.block(o, o, 5, 5) - arm.B.block(o, i, 5, 1) * K.block(i, o, 1, 5);
    EXPECT_LT(Eigen::EigenSolver<Eigen::MatrixXd>(Acl).eigenvalues().cwiseAbs().maxCoeff(), 0.99);
  }
  EXPECT_THROW(jd::per_joint_lqr(arm, 0.0), jd::ConfigError);
}

// The "stalled" stop: with a gradient tolerance no evaluation can reach (1e-300), the optimizer
// must say so and stop near the optimum instead of crawling to max iterations or the time limit
// (session 7: Armijo steps of 5e-17 were accepted at J's rounding floor until the 60 s limit).
// With the stall stop off it runs into max iterations, never "stalled". Also: on_iteration
// sees every accepted iteration, and the cost it reports never rises beyond J's rounding band.
TEST(StructuredH2, StallsAndSaysSoWhenTheToleranceIsOutOfReach) {
  const auto& m = arm_model();
  const jd::H2Problem p = jd::structured_h2_problem(m);
  const Eigen::MatrixXd K0 = jd::per_joint_lqr(m);
  const jd::StructuredH2Result converged = jd::minimize_structured_h2(p, K0);
  ASSERT_EQ(converged.stop, jd::H2Stop::kGradient);

  jd::StructuredH2Options o;
  o.gradient_tol = 1e-300;
  o.max_iterations = 3000;
  o.time_limit_s = 120.0;
  int calls = 0, last = 0;
  double previous = 1.0, worst_rise = 0.0;
  o.on_iteration = [&](const jd::H2IterationInfo& i) {
    ++calls;
    last = i.iteration;
    worst_rise = std::max(worst_rise, i.cost_ratio - previous);
    previous = i.cost_ratio;
  };
  const jd::StructuredH2Result r = jd::minimize_structured_h2(p, K0, o);
  std::cout << "tolerance 1e-300: stop " << jd::to_string(r.stop) << " after " << r.iterations
            << " iterations, relative gradient " << r.relative_gradient << ", J " << r.cost
            << " (converged " << converged.cost << ")\n";
  EXPECT_EQ(r.stop, jd::H2Stop::kStalled);
  EXPECT_EQ(jd::to_string(r.stop), "stalled");
  EXPECT_LT(r.iterations, 1000);
  EXPECT_LE(r.cost, converged.cost * (1.0 + 1e-9));
  EXPECT_LE(r.relative_gradient, jd::StructuredH2Options{}.gradient_tol);
  EXPECT_EQ(calls, r.iterations);
  EXPECT_EQ(last, r.iterations);
  EXPECT_LE(worst_rise, o.cost_noise);

  jd::StructuredH2Options off = o;
  off.stall_iterations = 0;
  off.max_iterations = 300;
  off.on_iteration = nullptr;
  const jd::StructuredH2Result r_off = jd::minimize_structured_h2(p, K0, off);
  EXPECT_NE(r_off.stop, jd::H2Stop::kStalled);
  EXPECT_LE(r_off.cost, converged.cost * (1.0 + 1e-9));

  jd::StructuredH2Options bad;
  bad.stall_iterations = -1;
  EXPECT_THROW(jd::minimize_structured_h2(p, K0, bad), jd::ConfigError);
  bad = {};
  bad.wolfe_c = bad.armijo_c;  // the curvature constant must be above Armijo's
  EXPECT_THROW(jd::minimize_structured_h2(p, K0, bad), jd::ConfigError);
  bad = {};
  bad.cost_noise = -1e-12;
  EXPECT_THROW(jd::minimize_structured_h2(p, K0, bad), jd::ConfigError);
}

// gauss_newton_start: BFGS from the inverse Gauss-Newton (Anderson-Moore) metric reaches the same
// optimum as from the scaled identity (the arm from the LMI gain), in fewer iterations (the point
// of the option: chain:32 in 212 instead of 665).
TEST(StructuredH2, GaussNewtonStartReachesTheSameOptimumInFewerIterations) {
  const auto& m = arm_model();
  const jd::Design lmi = jd::design_gains(m, jd::Structure::kDecentralized);
  const jd::H2Problem p = jd::structured_h2_problem(m);
  const Eigen::MatrixXd K0 = lmi.K.cwiseProduct(p.mask);
  jd::StructuredH2Options identity;
  identity.gauss_newton_start = false;
  const jd::StructuredH2Result a = jd::minimize_structured_h2(p, K0, identity);
  const jd::StructuredH2Result b = jd::minimize_structured_h2(p, K0);
  std::cout << "arm from the LMI: identity start " << a.iterations << " iterations, J " << a.cost
            << "; Gauss-Newton start " << b.iterations << ", J " << b.cost << "\n";
  EXPECT_EQ(a.stop, jd::H2Stop::kGradient);
  EXPECT_EQ(b.stop, jd::H2Stop::kGradient);
  EXPECT_NEAR(b.cost / a.cost, 1.0, 1e-9);
  EXPECT_LT((b.K - a.K).norm() / a.K.norm(), 1e-3);
  EXPECT_LT(b.iterations, a.iterations);
}

// The 16- and 32-joint chains stop on the relative gradient (first-order optimal), not on the
// time limit as before session 8 (Armijo steps at the rounding floor of J), at a cost ratio to
// the centralized LQR no worse than that run's (1.16058 and 1.12493). The time limit is set far
// above the design's few seconds so that a starved test process still reaches the stop this
// test is about (design time is measured by bench/designer_bench.cpp, BM_Design).
TEST(StructuredH2, LongChainsStopOnTheGradient) {
  for (const auto& [n, ratio] : {std::pair{16, 1.16058}, std::pair{32, 1.12493}}) {
    SCOPED_TRACE("chain:" + std::to_string(n));
    const auto yaml = jointnet::plant::resolve_robot_spec("chain:" + std::to_string(n));
    const auto robot = jointnet::plant::RobotModel::load(yaml);
    const auto m = jd::augmented_model_for(robot, jd::default_weights(n));
    jd::DesignOptions o;
    o.method = jd::Method::kStructuredH2;
    o.h2.time_limit_s = 240.0;
    const jd::Design d = jd::design_gains(m, jd::Structure::kDecentralized, o);
    std::cout << "chain:" << n << ": " << d.h2->iterations << " iterations, stop "
              << jd::to_string(d.h2->stop) << ", relative gradient " << d.h2->relative_gradient
              << ", ratio " << d.analysis.cost_ratio << "\n";
    EXPECT_EQ(d.h2->stop, jd::H2Stop::kGradient);
    EXPECT_LE(d.h2->relative_gradient, o.h2.gradient_tol);
    EXPECT_LE(d.analysis.cost_ratio, ratio * (1.0 + 1e-5));
    EXPECT_LT(d.analysis.spectral_radius, m.delta);
  }
}
