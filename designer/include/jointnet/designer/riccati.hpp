#pragma once

#include <Eigen/Core>

namespace jointnet::designer {

/// Solves the discrete Lyapunov (Stein) equation X = A X Aᵀ + W for a Schur-stable A
/// (spectral radius < 1) by the complex Schur form (Bartels-Stewart / Kitagawa), O(N³).
///   A  N×N, W  N×N symmetric.  Returns X (N×N, symmetrized).
/// Throws InfeasibleError if A is not Schur-stable, ConfigError on mismatched sizes.
Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& W);

/// Result of the discrete algebraic Riccati equation
///   X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q,   K = (R + BᵀXB)⁻¹ BᵀXA,   u = −K x.
struct DareResult {
  Eigen::MatrixXd X;               ///< N×N stabilizing solution
  Eigen::MatrixXd K;               ///< m×N optimal gain (u = −K x)
  double relative_residual = 0.0;  ///< ‖residual‖_F / max(1, ‖X‖_F)
  double spectral_radius = 0.0;    ///< of A − B K
  int doubling_steps = 0;          ///< structure-preserving doubling iterations
  int newton_steps = 0;            ///< Hewer (Newton-Kleinman) refinement steps
};

/// DARE by the structure-preserving doubling algorithm (Chu, Fan, Lin 2005) followed by Hewer's
/// Newton refinement on the Lyapunov solver; the residual and the closed-loop stability are
/// verified. A N×N, B N×m, Q N×N symmetric PSD, R m×m symmetric PD.
/// Throws InfeasibleError if no stabilizing solution exists ((A, B) not stabilizable) or the
/// residual does not reach `tol`.
DareResult solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, double tol = 1e-9);

}  // namespace jointnet::designer
