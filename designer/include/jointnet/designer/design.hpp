#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "jointnet/designer/analysis.hpp"
#include "jointnet/designer/augmented_model.hpp"
#include "jointnet/designer/lmi_design.hpp"
#include "jointnet/designer/riccati.hpp"
#include "jointnet/designer/structured_h2.hpp"
#include "jointnet/designer/weights.hpp"
#include "jointnet/plant/robot_model.hpp"

namespace jointnet::designer {

/// Which gain to design.
enum class Structure { kDecentralized, kCentralizedLmi, kLqr };

std::string to_string(Structure s);
/// Parses "decentralized" | "centralized-lmi" | "lqr"; throws ConfigError otherwise.
Structure parse_structure(const std::string& text);

/// How the decentralized gain is computed (`--method`).
enum class Method {
  kLmi,           ///< the paper's LMI-LQR (eqs. 14, 19-21) on CSDP: the default
  kStructuredH2,  ///< the true H2 cost minimized over block-diagonal K (structured_h2.hpp)
};
std::string to_string(Method m);
/// Parses "lmi" | "structured-h2"; throws ConfigError naming `option` and the value otherwise.
Method parse_method(const std::string& text, const std::string& option = "--method");

/// Where structured-H2 starts (`--h2-start`).
enum class H2Start {
  kAuto,         ///< the LMI gain up to kLmiStartMaxJoints joints, the per-joint LQR beyond
  kLmi,          ///< the LMI gain (the per-joint LQR if the LMI fails)
  kPerJointLqr,  ///< the per-joint LQR gains (per_joint_lqr), no LMI solve
};
/// Above this many joints kAuto skips the LMI: its solve grows as O(n^4) per iteration (1.2 s at
/// 8 joints, 5.9 s at 16 to an infeasibility certificate, 108 s at 32; bench/RESULTS.md) and it
/// has no solution on the 16- and 32-joint chains, while the per-joint LQR start reaches the same
/// optimum on the arm.
inline constexpr int kLmiStartMaxJoints = 8;
std::string to_string(H2Start s);
/// Parses "auto" | "lmi" | "per-joint-lqr"; throws ConfigError naming `option` and the value.
H2Start parse_h2_start(const std::string& text, const std::string& option = "--h2-start");

/// Everything a design takes besides the model and the structure.
struct DesignOptions {
  Method method = Method::kLmi;
  H2Start h2_start = H2Start::kAuto;  ///< structured-H2 only
  LmiOptions lmi;
  StructuredH2Options h2;
  /// false: the link velocity gain Kd is held at 0 (output feedback without the noisy link
  /// velocity; the five-gain format is unchanged). Structured-H2 only: K = Y P⁻¹ with a zero
  /// entry is not a convex constraint on (P, Y).
  bool link_velocity = true;
  /// Structured-H2 only (`--design-delay`): design for the loop with this many samples of
  /// command delay, u(k) = v(k − D) (the augmented state of delay.hpp; the agents unchanged).
  int design_delay = 0;
  /// Structured-H2 only (`--design-with-estimator`): the plant's velocity estimator in the
  /// design model (the Butterworth differentiator's b, a as in delay.hpp's
  /// velocity_filter_loop); empty: ideal sensors.
  std::vector<double> estimator_b, estimator_a;
};

/// Checks the combination of options a user gives: the delay in 0..200 samples, and the delay,
/// the estimator and Kd = 0 only with structured-h2. Throws ConfigError naming the options
/// (--design-delay, --design-with-estimator, --no-link-velocity) and the value.
void check_design_options(const DesignOptions& options);

/// A finished design with its analysis.
struct Design {
  Method method = Method::kLmi;
  Structure structure = Structure::kDecentralized;
  Eigen::MatrixXd K;             ///< n×5n, u = −K x (per-joint order)
  std::optional<LmiResult> lmi;  ///< the LMI solution (not for kLqr)
  DareResult lqr;                ///< the centralized LQR (DARE of (A, B)): the least H2 cost
  /// The DARE of (A/δ, B/δ): the optimum of the LMI problem without structure (with δ < 1 the
  /// disc constraint of (14) makes the LMI the LQR of the δ-scaled model; equal to `lqr` at δ = 1).
  /// Empty (K.size() == 0) if it could not be computed (very small δ).
  DareResult lqr_delta;
  double lqr_solve_ms = 0.0;
  /// Structured-H2 only: the optimization and where it started ("lmi", or "per-joint lqr" with
  /// the LMI's failure in start_note).
  std::optional<StructuredH2Result> h2;
  /// The cost the optimization minimized: h2->cost, the H2 cost of the designed loop (with the
  /// design delay and estimator if any; equal to analysis.h2_cost without them).
  double designed_loop_cost = 0.0;
  std::string start;
  std::string start_note;
  /// Structured-H2 from a per-joint LQR start outside the δ-disc: the γ-continuation stages and
  /// their BFGS iterations that made it stable (stabilize_structured); 0 otherwise.
  int stabilization_stages = 0;
  int stabilization_iterations = 0;
  DesignAnalysis analysis;
};

/// Designs the gain of `structure` for `model` and analyzes it. Runs the controllability check,
/// the DARE (reference and scaling) and, for the LMI structures, design_lmi().
Design design_gains(const AugmentedModel& model, Structure structure, LmiOptions options = {});

/// The same with a method: kLmi as above; kStructuredH2 (decentralized structure only, else
/// ConfigError) starts from the LMI gain, or, where the LMI fails (infeasible, solver failure) or
/// options.h2_start says so, from the per-joint LQR gains (per_joint_lqr) — and where those leave
/// the δ-disc, from the cheapest other block-diagonal start inside it (a prescribed degree of
/// stability, the block-diagonal part of the LQR, low-gain integral action; designer/README.md)
/// — and minimizes the true H2 cost over the block-diagonal gains (structured_h2_problem). Throws
/// InfeasibleError, listing every start and its spectral radius, when none is inside the δ-disc
/// and stabilize_structured() cannot bring one inside.
Design design_gains(const AugmentedModel& model, Structure structure, const DesignOptions& options);

/// The H2 problem of a decentralized gain on `model`: C = I, W = βI, the mask of eq. (9)
/// (each row only on its joint's five states), Kd held at 0 unless link_velocity.
H2Problem structured_h2_problem(const AugmentedModel& model, bool link_velocity = true);

/// The H2 problem of a decentralized gain on the loop with `delay` samples of command delay and,
/// if b/a are given, the velocity estimator (delay.hpp's loops): state s = [x; filter states;
/// w_1..w_D] with w_1(k+1) = u(k), the plant driven by w_D; the gain sees C s = what the agents
/// measure; Q on x, W = βI on x. delay = 0 and no estimator: structured_h2_problem(model).
/// Throws ConfigError on delay < 0 or > 200 or bad filter coefficients.
H2Problem structured_h2_problem(const AugmentedModel& model, bool link_velocity, int delay,
                                const std::vector<double>& b, const std::vector<double>& a);

/// The block-diagonal gain of the n single-joint LQRs: joint i's DARE on its own 5×5 block of A,
/// its 5×1 block of B and its blocks of Q and R (the coupling ignored). With radius < 1 each
/// joint's DARE is that of (A_ii/radius, B_ii/radius): its own closed loop then has every root
/// inside the disc of that radius (a prescribed degree of stability, a margin against the
/// coupling the single-joint designs ignore). Throws InfeasibleError if a joint's own block is
/// not stabilizable, ConfigError unless 0 < radius <= 1.
Eigen::MatrixXd per_joint_lqr(const AugmentedModel& model, double radius = 1.0);

/// The augmented model of a robot at its home posture: plant::linearize_at_home at the robot's
/// sample period, then augment() with `weights`.
AugmentedModel augmented_model_for(const plant::RobotModel& robot, const DesignWeights& weights);

}  // namespace jointnet::designer
