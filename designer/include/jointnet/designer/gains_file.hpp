#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace jointnet::designer {

/// The five gains of one joint, K_i = [Kp, Kd, Kpm, Kdm, Kz] (eq. 10), in the sign convention of
/// the paper's Table I with u_i = −K_i x_i, x_i = [q_i, q̇_i, θ_i, θ̇_i, z_i].
struct JointGains {
  double kp = 0.0;   ///< link position (V/rad)
  double kd = 0.0;   ///< link velocity (V·s/rad)
  double kpm = 0.0;  ///< motor position (V/rad)
  double kdm = 0.0;  ///< motor velocity (V·s/rad)
  double kz = 0.0;   ///< integrator (V/(rad·sample))
  std::array<double, 5> as_array() const { return {kp, kd, kpm, kdm, kz}; }
};

/// A set of decentralized gains plus the metadata of where they came from.
struct GainSet {
  std::vector<JointGains> joints;  ///< joints 1..n in order
  std::string robot;               ///< robot name (informative)
  std::string structure = "decentralized";
  std::string integrator_on = "motor_position";  ///< motor_position | link_position
  double period_s = 0.001;                       ///< T the gains were designed for
  double h2_cost = 0.0;                          ///< informative
};

/// Builds a GainSet from a block-diagonal n×5n K. Throws ConfigError if K has a nonzero entry
/// off its 1×5 joint blocks (a centralized gain cannot be run by per-joint controllers).
GainSet gains_from_matrix(const Eigen::MatrixXd& K);

/// The n×5n block-diagonal K of a GainSet.
Eigen::MatrixXd gains_to_matrix(const GainSet& gains);

/// Writes the gains file (YAML):
///     format: jointnet-gains-1
///     robot: compact_arm
///     structure: decentralized
///     integrator_on: motor_position
///     period_s: 0.001
///     sign_convention: "u_i = -(Kp q + Kd qd + Kpm th + Kdm thd + Kz z)"
///     joints:
///       - {joint: 1, Kp: -8.24, Kd: 5.72, Kpm: 103.57, Kdm: 0.58, Kz: -0.5}
/// Throws ConfigError if the file cannot be written.
void write_gains_yaml(const std::filesystem::path& path, const GainSet& gains);

/// Loads and validates a gains file. Throws ConfigError naming the file, field and value on: a
/// missing file, bad YAML, a wrong `format`, unknown keys, missing or non-finite gains, joint
/// numbers not 1..n in order, period_s ≤ 0, or (if expected_joints > 0) a joint count other than
/// expected_joints.
GainSet load_gains_yaml(const std::filesystem::path& path, int expected_joints = 0);

}  // namespace jointnet::designer
