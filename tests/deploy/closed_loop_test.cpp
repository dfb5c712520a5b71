// The in-process closed loop (runtime/closed_loop.hpp) and the trace CSV: determinism, input
// validation, a bit-exact CSV round trip, and the nonlinear loop against the designer's linear
// discrete closed loop (A - BK) for a 1 degree step.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "jointnet/deploy/analysis/metrics.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/deploy/closed_loop/closed_loop.hpp"
#include "jointnet/designer/analysis.hpp"
#include "jointnet/plant/errors.hpp"
#include "jointnet/plant/linearization.hpp"
#include "runtime_test_support.hpp"

namespace jointnet {
namespace {

using deploy::Trace;
using runtime_test::arm_design;
using runtime_test::kArm;
using runtime_test::step_references;

constexpr double kDeg = std::numbers::pi / 180.0;

const plant::RobotModel& arm() {
  static const plant::RobotModel m = plant::RobotModel::load(kArm);
  return m;
}

/// Bit-for-bit equality of two doubles, NaN equal to NaN.
bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void expect_traces_identical(const Trace& a, const Trace& b) {
  ASSERT_EQ(a.rows, b.rows);
  ASSERT_EQ(a.num_joints, b.num_joints);
  for (std::size_t k = 0; k < a.rows; ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    ASSERT_EQ(a.tick[k], b.tick[k]);
    ASSERT_TRUE(same(a.time_s[k], b.time_s[k])) << "row " << k;
    for (Eigen::Index j = 0; j < a.x_true.cols(); ++j) {
      ASSERT_TRUE(same(a.x_true(r, j), b.x_true(r, j))) << "row " << k << " col " << j;
      ASSERT_TRUE(same(a.x_measured(r, j), b.x_measured(r, j))) << "row " << k << " col " << j;
    }
    for (int i = 0; i < a.num_joints; ++i) {
      ASSERT_TRUE(same(a.u(r, i), b.u(r, i))) << "row " << k << " joint " << i + 1;
      ASSERT_TRUE(same(a.reference(r, i), b.reference(r, i))) << "row " << k;
    }
  }
}

TEST(RuntimeTrace, CsvRoundTripIsBitExactIncludingNanAndLatency) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  Trace t;
  const int n = 3;
  t.allocate(n, 0.001, 25, true);
  for (std::size_t k = 0; k < 20; ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    t.tick[k] = k;
    t.time_s[k] = 0.001 * static_cast<double>(k);
    for (int j = 0; j < 4 * n; ++j) {
      t.x_true(r, j) = normal(rng) * std::pow(10.0, j - 6);
      t.x_measured(r, j) = normal(rng) / 3.0;
    }
    for (int i = 0; i < n; ++i) {
      t.u(r, i) = k % 7 == 3 ? std::numeric_limits<double>::quiet_NaN() : normal(rng) * 24.0;
      t.reference(r, i) = normal(rng) * 1e-17;
      t.state_publish_ns(r, i) = 1234567890123 + static_cast<std::int64_t>(k);
      t.plant_receive_ns(r, i) = -5;
      t.apply_offset_s(r, i) = normal(rng) * 1e-4;
    }
    t.rows = k + 1;
  }
  const auto path = std::filesystem::path(::testing::TempDir()) / "runtime_trace_roundtrip.csv";
  deploy::write_trace_csv(path, t);
  const Trace back = deploy::read_trace_csv(path);
  expect_traces_identical(t, back);
  ASSERT_TRUE(back.has_latency());
  for (std::size_t k = 0; k < t.rows; ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    for (int i = 0; i < n; ++i) {
      EXPECT_EQ(back.state_publish_ns(r, i), t.state_publish_ns(r, i));
      EXPECT_EQ(back.plant_receive_ns(r, i), -5);
      EXPECT_TRUE(same(back.apply_offset_s(r, i), t.apply_offset_s(r, i)));
    }
  }
  EXPECT_DOUBLE_EQ(back.period_s, 0.001);
}

TEST(RuntimeTrace, ReadRejectsBadFilesNamingFileAndLine) {
  const auto dir = std::filesystem::path(::testing::TempDir());
  EXPECT_THROW(deploy::read_trace_csv(dir / "no_such_trace.csv"), plant::ConfigError);
  const auto bad = dir / "runtime_bad_trace.csv";
  {
    std::ofstream f(bad);
    f << "tick,t,r1,q1,qd1,th1,thd1,m_q1,m_qd1,m_th1,m_thd1,u1\n0,0,0,0,0,0,0,0,0,0,0,0\n"
         "1,0.001,0,zero,0,0,0,0,0,0,0,0\n";
  }
  try {
    deploy::read_trace_csv(bad);
    FAIL() << "expected a ConfigError";
  } catch (const plant::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("zero"), std::string::npos) << e.what();
  }
}

TEST(RuntimeClosedLoop, IsDeterministicWithRealSensors) {
  const auto& d = arm_design();
  const int n = arm().num_joints();
  const auto refs = step_references(n, -1, 2.0 * kDeg, 50, arm().sample_period_s());
  deploy::ClosedLoopOptions o;
  o.ticks = 400;
  const Trace a = deploy::run_closed_loop_in_process(arm(), d.gains, refs, o);
  const Trace b = deploy::run_closed_loop_in_process(arm(), d.gains, refs, o);
  expect_traces_identical(a, b);
  EXPECT_EQ(a.rows, 400u);
  // The quantized sensors really are on: measured motor positions are multiples of the step.
  int differ = 0;
  for (std::size_t k = 0; k < a.rows; ++k)
    for (Eigen::Index j = 0; j < 4 * n; ++j)
      differ += a.x_true(static_cast<Eigen::Index>(k), j) !=
                a.x_measured(static_cast<Eigen::Index>(k), j);
  EXPECT_GT(differ, 0);
  // Row k's u is the controller's answer to row k's reference (reference applied from tick 50).
  EXPECT_EQ(a.reference(49, 0), 0.0);
  EXPECT_EQ(a.reference(50, 0), 2.0 * kDeg);
}

TEST(RuntimeClosedLoop, TakesOverAtTheDrivesVoltageAtTickZeroAsTheAgentsDo) {
  const auto& d = arm_design();
  const int n = arm().num_joints();
  // Hold references at the home equilibrium's motor positions (the integrator is on theta).
  const plant::Equilibrium eq = plant::static_equilibrium(arm(), Eigen::VectorXd::Zero(n));
  std::vector<double> theta_eq(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) theta_eq[static_cast<std::size_t>(i)] = eq.x[2 * n + i];
  const auto refs = step_references(n, -1, 0.0, 0, arm().sample_period_s(), theta_eq);
  deploy::ClosedLoopOptions o;
  o.ticks = 1000;
  o.plant.ideal_sensors = true;
  const Trace a = deploy::run_closed_loop_in_process(arm(), d.gains, refs, o);
  // Tick 0's command is the home equilibrium's holding voltage (what jointnet-plant's drives
  // apply before the first command), so the arm stays at home from the start (issue 12).
  const Eigen::VectorXd& hold = eq.u;
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(a.u(0, i), hold[i], 1e-9 * std::max(1.0, std::abs(hold[i]))) << "joint " << i + 1;
    for (std::size_t k = 0; k < a.rows; ++k) worst = std::max(worst, std::abs(a.q(k, i)));
  }
  EXPECT_LE(worst, 1e-3);  // within 1 mrad of home without any hold phase
  // Another drive voltage: tick 0 takes over at it.
  o.initial_u.assign(static_cast<std::size_t>(n), 1.5);
  const Trace b = deploy::run_closed_loop_in_process(arm(), d.gains, refs, o);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(b.u(0, i), 1.5, 1e-9) << "joint " << i + 1;
  // A fixed z(0) (the linear comparison) does not take over: z(0) = 0 gives -K x(0).
  o.initial_u.clear();
  o.initial_integrator.assign(static_cast<std::size_t>(n), 0.0);
  const Trace c = deploy::run_closed_loop_in_process(arm(), d.gains, refs, o);
  EXPECT_GT(std::abs(c.u(0, 1) - hold[1]), 1e-3);
  // Bad initial_u: the wrong count, or not finite.
  o.initial_integrator.clear();
  o.initial_u = {0.0};
  EXPECT_THROW(deploy::run_closed_loop_in_process(arm(), d.gains, refs, o), plant::ConfigError);
  o.initial_u.assign(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  try {
    deploy::run_closed_loop_in_process(arm(), d.gains, refs, o);
    FAIL() << "expected a ConfigError";
  } catch (const plant::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("initial_u[0]"), std::string::npos) << e.what();
  }
}

TEST(RuntimeClosedLoop, RejectsBadInputWithTheJointNamed) {
  const auto& d = arm_design();
  const int n = arm().num_joints();
  const auto refs = step_references(n, 0, kDeg, 0, arm().sample_period_s());
  deploy::ClosedLoopOptions o;
  o.ticks = 3;
  auto few = d.gains;
  few.pop_back();
  EXPECT_THROW(deploy::run_closed_loop_in_process(arm(), few, refs, o), plant::ConfigError);
  auto nan = d.gains;
  nan[2].k[1] = std::numeric_limits<double>::quiet_NaN();
  try {
    deploy::run_closed_loop_in_process(arm(), nan, refs, o);
    FAIL() << "expected a ConfigError";
  } catch (const plant::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("joint 3"), std::string::npos) << e.what();
  }
  auto swapped = d.gains;
  std::swap(swapped[0], swapped[1]);
  EXPECT_THROW(deploy::run_closed_loop_in_process(arm(), swapped, refs, o), plant::ConfigError);
  auto bad_ref = refs;
  bad_ref[1].period_s = 0.0;
  EXPECT_THROW(deploy::run_closed_loop_in_process(arm(), d.gains, bad_ref, o), plant::ConfigError);
  o.initial_integrator = {0.0};
  EXPECT_THROW(deploy::run_closed_loop_in_process(arm(), d.gains, refs, o), plant::ConfigError);
}

/// What holds the arm at home: each joint's integrator state z0 with which its law gives the
/// holding voltage (u = -K4 x_eq - Kz z0 = u0), and its reference at the equilibrium motor
/// position.
struct HomeHold {
  std::vector<double> z0, offsets;
};
template <class Gains>
HomeHold home_hold(const Gains& gains, const plant::Equilibrium& eq, int n) {
  HomeHold h{std::vector<double>(static_cast<std::size_t>(n)),
             std::vector<double>(static_cast<std::size_t>(n))};
  for (int i = 0; i < n; ++i) {
    const auto& k = gains[static_cast<std::size_t>(i)].k;
    double k4x = 0.0;
    for (int c = 0; c < 4; ++c) k4x += k[static_cast<std::size_t>(c)] * eq.x[c * n + i];
    h.z0[static_cast<std::size_t>(i)] = -(eq.u[i] + k4x) / k[4];
    h.offsets[static_cast<std::size_t>(i)] = eq.x[2 * n + i];
  }
  return h;
}

/// The linear discrete closed loop of the designer's augmented model (eq. 6) about the home
/// equilibrium, with the same control law and initial state as the nonlinear run:
///   d(k+1) = A d(k) + B (u(k) - u0) + Br (r(k) - θ_eq),  d = per-joint [x - x_eq; z],
///   u(k) = -K (x_eq + d(k))  (no saturation: the test checks |u| stays below V_max).
/// Returns q_i(k) (absolute) per tick, rows × n.
deploy::TickMatrix linear_prediction(const designer::AugmentedModel& m, const Eigen::MatrixXd& K,
                                     const plant::Equilibrium& eq,
                                     const std::vector<agents::ReferenceSpec>& refs,
                                     const std::vector<double>& z0, std::uint64_t ticks) {
  const int n = m.num_joints;
  Eigen::VectorXd xeq = Eigen::VectorXd::Zero(5 * n);  // per-joint order, z = 0
  Eigen::VectorXd theta_eq(n);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 4; ++c) xeq[5 * i + c] = eq.x[c * n + i];
    theta_eq[i] = eq.x[2 * n + i];
  }
  Eigen::VectorXd d = Eigen::VectorXd::Zero(5 * n);
  for (int i = 0; i < n; ++i) d[5 * i + 4] = z0[static_cast<std::size_t>(i)];
  deploy::TickMatrix q(static_cast<Eigen::Index>(ticks), n);
  Eigen::VectorXd r(n);
  for (std::uint64_t k = 0; k < ticks; ++k) {
    for (int i = 0; i < n; ++i) {
      q(static_cast<Eigen::Index>(k), i) = xeq[5 * i] + d[5 * i];
      r[i] = agents::reference_at(refs[static_cast<std::size_t>(i)], k);
    }
    const Eigen::VectorXd u = -K * (xeq + d);
    d = (m.A * d + m.B * (u - eq.u) + m.Br * (r - theta_eq)).eval();
  }
  return q;
}

TEST(RuntimeClosedLoop, NonlinearStepStaysWithinTwoPercentOfTheLinearPrediction) {
  const auto& d = arm_design();
  const plant::RobotModel& robot = arm();
  const int n = robot.num_joints();
  const double T = robot.sample_period_s();
  const plant::Equilibrium eq = plant::linearize_at_home(robot).equilibrium;
  // Start at the home equilibrium, each integrator where the controller gives the holding
  // voltage u0 (u = -K4 x_eq - Kz z0 = u0), and each reference at the equilibrium motor position:
  // then the home posture is an equilibrium of the nonlinear loop and the step is the only input.
  const auto [z0, offsets] = home_hold(d.gains, eq, n);
  const double step = 1.0 * kDeg;
  const std::uint64_t ticks = 2000, start = 100;
  for (int j = -1; j < n; ++j) {  // each joint in turn, then all together
    SCOPED_TRACE(j < 0 ? std::string("all joints") : "joint " + std::to_string(j + 1));
    const auto refs = step_references(n, j, step, start, T, offsets);
    deploy::ClosedLoopOptions o;
    o.ticks = ticks;
    o.plant.ideal_sensors = true;
    o.initial_integrator = z0;
    const Trace nl = deploy::run_closed_loop_in_process(robot, d.gains, refs, o);
    const deploy::TickMatrix lin = linear_prediction(d.model, d.design.K, eq, refs, z0, ticks);
    double worst = 0.0, max_u = 0.0;
    for (std::size_t k = 0; k < ticks; ++k)
      for (int i = 0; i < n; ++i) {
        const auto r = static_cast<Eigen::Index>(k);
        worst = std::max(worst, std::abs(nl.q(k, i) - lin(r, i)));
        max_u = std::max(max_u, std::abs(nl.u(r, i)));
      }
    // Before the step the loop holds its equilibrium (no hidden transient).
    for (int i = 0; i < n; ++i) EXPECT_NEAR(nl.q(start - 1, i), eq.x[i], 1e-9 * step);
    // The step really happened: the stepped joint moved by most of it.
    const int probe = j < 0 ? 0 : j;
    EXPECT_GT(nl.q(ticks - 1, probe) - nl.q(0, probe), 0.8 * step);
    EXPECT_LT(max_u, robot.joint(0).voltage_limit);  // unsaturated, as the linear model assumes
    EXPECT_LE(worst, 0.02 * step) << "max |q_nonlinear - q_linear| = " << worst << " rad";
    std::printf(
        "[ step %s ] max |q_nl - q_lin| = %.3e rad = %.3f%% of the step; max |u| = %.2f V\n",
        j < 0 ? "all" : std::to_string(j + 1).c_str(), worst, 100.0 * worst / step, max_u);
  }
}

// The settling time the run's step-window warning is based on (designer::step_settling_time_s,
// on the linear model) is the nonlinear loop's own: each joint's 10° step in the in-process loop,
// judged by the run's own step_metrics over a long window, settles within 10 % of it.
TEST(RuntimeClosedLoop, TheDesignedSettlingTimeIsTheNonlinearLoopsOwn) {
  const auto& d = arm_design();
  const plant::RobotModel& robot = arm();
  const int n = robot.num_joints();
  const double T = robot.sample_period_s();
  const Eigen::VectorXd designed = designer::step_settling_time_s(d.model, d.design.K);
  const plant::Equilibrium eq = plant::linearize_at_home(robot).equilibrium;
  const auto [z0, offsets] = home_hold(d.gains, eq, n);  // start at home, holding it
  const double step = 10.0 * kDeg;
  const std::uint64_t ticks = 6000, start = 100;
  for (int j = 0; j < n; ++j) {
    const auto refs = step_references(n, j, step, start, T, offsets);
    deploy::ClosedLoopOptions o;
    o.ticks = ticks;
    o.plant.ideal_sensors = true;
    o.initial_integrator = z0;
    const Trace nl = deploy::run_closed_loop_in_process(robot, d.gains, refs, o);
    std::vector<double> t, y, u;
    for (std::size_t k = 0; k < ticks; ++k) {
      t.push_back(nl.time_s[k]);
      y.push_back(nl.q(k, j));
      u.push_back(nl.u(static_cast<Eigen::Index>(k), j));
    }
    const deploy::StepMetrics m =
        deploy::step_metrics(t, y, u, static_cast<double>(start) * T, y[start - 1], step);
    ASSERT_TRUE(m.settled) << "joint " << j + 1;
    ASSERT_TRUE(std::isfinite(designed(j))) << "joint " << j + 1;
    EXPECT_NEAR(m.settling_time_s, designed(j), 0.1 * designed(j)) << "joint " << j + 1;
    std::printf("[ settling ] joint %d: designed %.3f s, nonlinear loop %.3f s\n", j + 1,
                designed(j), m.settling_time_s);
  }
  // Bad arguments are refused; a horizon too short to settle gives NaN.
  EXPECT_THROW(designer::step_settling_time_s(d.model, d.design.K, 0.0), plant::ConfigError);
  EXPECT_THROW(designer::step_settling_time_s(d.model, d.design.K, 0.02, -1.0), plant::ConfigError);
  EXPECT_TRUE(
      designer::step_settling_time_s(d.model, d.design.K, 0.02, 0.05).array().isNaN().all());
}

// --- the realtime sample split (SampleIntegrator) ---------------------------------------------

TEST(RuntimeSampleIntegrator, SplitsTheSampleAtTheArrivalOffsets) {
  const plant::RobotModel& robot = arm();
  const int n = robot.num_joints();
  const double T = robot.sample_period_s();
  plant::PlantOptions o;
  o.ideal_sensors = true;
  plant::PlantStepper a(robot, o), b(robot, o);
  plant::SampleIntegrator s(a);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  // Sample 0: joint 1 at 0.2 T, joint 3 at 0.6 T, joint 2 "at 0.4 T" but taken after joint 3 (it
  // takes effect at 0.6 T), joint 4 "after the end" (at T: no effect in this sample).
  s.begin();
  double at = -1.0;
  ASSERT_TRUE(s.apply(0, 2.0, 0.2 * T, &at).ok());
  EXPECT_DOUBLE_EQ(at, 0.2 * T);
  ASSERT_TRUE(s.apply(2, -1.0, 0.6 * T, &at).ok());
  ASSERT_TRUE(s.apply(1, 0.5, 0.4 * T, &at).ok());
  EXPECT_DOUBLE_EQ(at, 0.6 * T);
  ASSERT_TRUE(s.apply(3, 3.0, 1.5 * T, &at).ok());
  EXPECT_DOUBLE_EQ(at, T);
  ASSERT_TRUE(s.finish().ok());
  // The same by hand.
  ASSERT_TRUE(b.advance(u, 0.2 * T).ok());
  u[0] = 2.0;
  ASSERT_TRUE(b.advance(u, 0.6 * T - 0.2 * T).ok());
  u[2] = -1.0;
  u[1] = 0.5;
  ASSERT_TRUE(b.advance(u, T - 0.6 * T).ok());
  u[3] = 3.0;
  for (int j = 0; j < 4 * n; ++j) EXPECT_EQ(a.state()[j], b.state()[j]) << j;
  EXPECT_EQ(a.time(), b.time());
  EXPECT_EQ(s.held(), u);
  // Sample 1: a command at offset 0 and nothing else is the plain zero-order hold.
  s.begin();
  ASSERT_TRUE(s.apply(0, 1.0, -0.3 * T, &at).ok());
  EXPECT_EQ(at, 0.0);
  ASSERT_TRUE(s.finish().ok());
  u[0] = 1.0;
  ASSERT_TRUE(b.advance(u, T).ok());
  for (int j = 0; j < 4 * n; ++j) EXPECT_EQ(a.state()[j], b.state()[j]) << j;
}

TEST(RuntimeSampleIntegrator, AnEarlierArrivalActsLongerOnTheMotor) {
  // A voltage step on joint 1's motor from rest: the motor velocity at the end of the sample
  // grows with the time the new voltage acted, i.e. it falls as the arrival offset grows.
  const plant::RobotModel& robot = arm();
  const double T = robot.sample_period_s();
  const int n = robot.num_joints();
  std::vector<double> thetad;
  for (double offset : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    plant::PlantOptions o;
    o.ideal_sensors = true;
    plant::PlantStepper p(robot, o);
    plant::SampleIntegrator s(p);
    const Eigen::VectorXd u0 = plant::linearize_at_home(robot).equilibrium.u;
    for (int i = 0; i < n; ++i) ASSERT_TRUE(s.apply(i, u0[i], 0.0).ok());  // hold gravity
    ASSERT_TRUE(s.apply(0, u0[0] + 5.0, offset * T).ok());
    ASSERT_TRUE(s.finish().ok());
    EXPECT_NEAR(p.time(), T, 1e-15);
    thetad.push_back(p.state()[3 * n + 0]);
  }
  for (std::size_t m = 1; m < thetad.size(); ++m) EXPECT_LT(thetad[m], thetad[m - 1]) << m;
  EXPECT_NEAR(thetad.back(), 0.0, 1e-9);  // arrived at the end: no effect in this sample
  EXPECT_GT(thetad.front(), 0.0);
}

}  // namespace
}  // namespace jointnet
