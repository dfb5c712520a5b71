#pragma once

#include <Eigen/Core>

namespace jointnet::designer {

/// Solves the discrete Lyapunov (Stein) equation X = A X Aᵀ + W for a Schur-stable A
/// (spectral radius < 1) by the complex Schur form (Bartels-Stewart / Kitagawa), O(N³). Used by
/// the DARE, the analysis and the LMI's scaling (their numerics as before session 8; the
/// structured-H2 optimizer uses the real-arithmetic solves below).
///   A  N×N, W  N×N symmetric.  Returns X (N×N, symmetrized).
/// Throws InfeasibleError if A is not Schur-stable, ConfigError on mismatched sizes.
Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& W);

/// A checked solution of X = A X Aᵀ + W.
struct LyapunovSolution {
  Eigen::MatrixXd X;               ///< N×N symmetric
  double relative_residual = 0.0;  ///< ‖X − A X Aᵀ − W‖_F / max(‖X‖_F, ‖W‖_F)
  double spectral_radius = 0.0;    ///< of A (from its Schur form)
};

/// solve_discrete_lyapunov() with its residual checked: throws SolverError when the relative
/// residual exceeds `tol` (and as solve_discrete_lyapunov otherwise).
LyapunovSolution solve_discrete_lyapunov_checked(const Eigen::MatrixXd& A, const Eigen::MatrixXd& W,
                                                 double tol = 1e-8);

/// X = A_cl X A_clᵀ + W in real arithmetic: the real Schur form (LAPACK dgees) and Kitagawa's
/// recursion on its 1×1 and 2×2 blocks, the basis changes and the residual on BLAS dgemm (at 160
/// states ≈ 5× the complex solve). Stable means ρ < 1 less the eigenvalues' rounding (≈ 100 ε
/// ‖A‖_F: a marginal |λ| = 1 rounded to 1 − 2e-16 is not stable). Residual checked as
/// solve_discrete_lyapunov_checked(). The structured-H2 optimizer's cost-only evaluations.
LyapunovSolution solve_closed_loop_covariance(const Eigen::MatrixXd& A_cl, const Eigen::MatrixXd& W,
                                              double tol = 1e-8);

/// Both Gramians of a closed loop from ONE real Schur form of A_cl, in real arithmetic as
/// solve_closed_loop_covariance() (A_cl = U T Uᵀ, so
/// A_clᵀ = U Tᵀ Uᵀ):  P = A_cl P A_clᵀ + W_c  and  L = A_clᵀ L A_cl + W_o.  Each residual is
/// checked (SolverError above `tol`); InfeasibleError if A_cl is not Schur-stable; ConfigError on
/// mismatched sizes. What the H2 gradient of structured_h2.hpp needs.
struct LyapunovPair {
  Eigen::MatrixXd P;  ///< the controllability Gramian (state covariance)
  Eigen::MatrixXd L;  ///< the observability Gramian (cost-to-go)
  double residual_P = 0.0;
  double residual_L = 0.0;
  double spectral_radius = 0.0;
};
LyapunovPair solve_closed_loop_gramians(const Eigen::MatrixXd& A_cl, const Eigen::MatrixXd& W_c,
                                        const Eigen::MatrixXd& W_o, double tol = 1e-8);

/// The same, but a closed loop whose spectral radius is not below `radius_limit` (≤ 1) is not an
/// error: the Schur form (the one factorization both solves need) is computed first and, with
/// ρ(A_cl) ≥ radius_limit, the result has only spectral_radius set (P and L empty) and nothing
/// else is computed. Used by the structured-H2 line search, which refuses such trial gains.
LyapunovPair closed_loop_gramians_within(const Eigen::MatrixXd& A_cl, const Eigen::MatrixXd& W_c,
                                         const Eigen::MatrixXd& W_o, double radius_limit,
                                         double tol = 1e-8);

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
