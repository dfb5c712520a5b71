#pragma once

#include <Eigen/Core>
#include <vector>

#include "jointnet/designer/weights.hpp"

namespace jointnet::designer {

/// Number of states per joint in the augmented model: [q_i, q̇_i, θ_i, θ̇_i, z_i].
inline constexpr int kStatesPerJoint = 5;

/// The augmented discrete model of eq. (6), x(k+1) = A x(k) + B u(k) + B_r r(k), already permuted
/// to per-joint order x = [x_1; …; x_n], x_i = [q_i, q̇_i, θ_i, θ̇_i, z_i], with the weights
/// permuted the same way. All designs and analyses work on this value.
struct AugmentedModel {
  int num_joints = 0;         ///< n
  double period_s = 0.0;      ///< T (s)
  Eigen::MatrixXd A;          ///< 5n×5n
  Eigen::MatrixXd A_minus_I;  ///< A − I (5n×5n), formed without cancellation: [F − I, 0; −E, 0]
  Eigen::MatrixXd B;          ///< 5n×n   (input: voltages, V)
  Eigen::MatrixXd Br;         ///< 5n×n   (input: references r, rad)
  Eigen::MatrixXd Q;          ///< 5n×5n
  Eigen::MatrixXd R;          ///< n×n
  double beta = 0.01;
  double delta = 0.99999;
  IntegratorOn integrator = IntegratorOn::kMotorPosition;

  int num_states() const { return kStatesPerJoint * num_joints; }
};

/// Index in per-joint order of component `c` (0 = q, 1 = q̇, 2 = θ, 3 = θ̇, 4 = z) of joint `i`
/// (0-based).
inline int per_joint_index(int joint, int component) { return kStatesPerJoint * joint + component; }

/// The permutation from original order [q; q̇; θ; θ̇; z] to per-joint order: x_pj = Π x_orig,
/// returned as the index map perm[pj] = orig (length 5n).
std::vector<int> per_joint_permutation(int num_joints);

/// Builds the augmented model (eq. 6) from the ZOH-discretized plant (eq. 4).
///   F        4n×4n, original order [q; q̇; θ; θ̇]
///   H        4n×n
///   weights  in original order (see DesignWeights); validated here
///   period_s T (s), > 0
///   F_minus_I optional 4n×4n F − I computed without cancellation (pass an empty matrix to
///            have it formed as F − I)
/// Throws ConfigError on wrong dimensions, non-finite entries, bad weights or T ≤ 0.
AugmentedModel augment(const Eigen::MatrixXd& F, const Eigen::MatrixXd& H,
                       const DesignWeights& weights, double period_s,
                       const Eigen::MatrixXd& F_minus_I = Eigen::MatrixXd());

/// Checks the augmented pair (A, B) for controllability with the PBH test on a diagonally
/// balanced copy: for every eigenvalue λ of A, [A − λI, B] must have full row rank. Returns the
/// smallest relative singular value found (≥ 0); throws InfeasibleError naming the uncontrollable
/// eigenvalue when it is below `tol`.
double check_controllable(const AugmentedModel& model, double tol = 1e-9);

}  // namespace jointnet::designer
