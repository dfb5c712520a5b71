#pragma once
/// Structured-optimal gains (issue 13): minimizes the true discrete H2 cost of a static gain with
/// a prescribed sparsity (decentralized: each joint's row only on its own five states; optionally
/// further zeros, e.g. Kd = 0) over the gains themselves, keeping the closed loop inside the disc
/// of radius δ. Unlike the LMI of eqs. (14, 19, 20), whose block-diagonal P is only a sufficient
/// condition, this is first-order optimal on the structure (a local optimum of the nonconvex
/// problem).
///
/// Problem (general static output feedback, which covers state feedback, a loop delay of d
/// samples and the plant's velocity estimator):
///   s(k+1) = A s(k) + B u(k) + η,  E[ηηᵀ] = W,   u = −K y,  y = C s,
///   A_cl = A − B K C,   P = A_cl P A_clᵀ + W  (discrete Lyapunov),
///   J(K) = tr(Q P) + tr(R K C P Cᵀ Kᵀ) = tr(L W),   L = A_clᵀ L A_cl + Q + Cᵀ Kᵀ R K C,
///   ∇J = 2 (R K C − Bᵀ L A_cl) P Cᵀ   (masked to the free gains).
/// With C = I, W = βI this is exactly `h2_cost()` of analysis.hpp (eqs. 11, 17).
///
/// Method: BFGS on the free gains in scaled units (each gain multiplied by the standard deviation
/// of its measurement at the start, so gains of states with very different sizes are comparable),
/// the cost divided by its value at the start; a strong-Wolfe line search (bracketing, cubic
/// interpolation) that rejects every trial gain whose closed loop is not strictly inside the
/// δ-disc (spectral radius from the Schur form the Lyapunov solves use). Near the optimum the
/// cost stops changing measurably long before the gradient does (a relative change of 1e-13 in
/// J is a change of √1e-13 in the gains along a stiff direction): there the line search judges
/// a trial by its slope (Hager-Zhang's approximate Wolfe condition), so the iterate keeps
/// approaching first-order optimality at the accuracy of the gradient. Stops on the relative
/// gradient norm (first-order optimality on the structure), or says which other stop fired
/// ("stalled" when neither the cost nor the gradient improves any more).

#include <Eigen/Core>
#include <functional>
#include <string>

namespace jointnet::designer {

/// The H2 problem: sizes S states, n inputs, m measurements.
struct H2Problem {
  Eigen::MatrixXd A;  ///< S×S
  Eigen::MatrixXd B;  ///< S×n (V)
  Eigen::MatrixXd C;  ///< m×S: what the gain sees (identity for state feedback)
  Eigen::MatrixXd Q;  ///< S×S state penalty, symmetric PSD
  Eigen::MatrixXd R;  ///< n×n input penalty, symmetric PD
  Eigen::MatrixXd W;  ///< S×S noise covariance, symmetric PSD (βI on the plant states)
  /// n×m: 1 where the gain K(i, j) is free, 0 where it is held at zero (the structure).
  Eigen::MatrixXd mask;
  double delta = 1.0;  ///< the closed loop must have spectral radius < δ, δ in (0, 1]
};

/// J(K) and what comes with it.
struct H2Evaluation {
  double cost = 0.0;               ///< J(K)
  double spectral_radius = 0.0;    ///< of A − B K C
  Eigen::MatrixXd gradient;        ///< n×m ∇J, masked (only with_gradient)
  double lyapunov_residual = 0.0;  ///< the larger relative residual of the two Lyapunov solves
};

/// Evaluates J(K) (and ∇J if with_gradient) with one Schur form of A_cl for both Lyapunov
/// equations; each solve is checked (relative residual ≤ 1e-8, else SolverError). Throws
/// ConfigError on inconsistent sizes, InfeasibleError when A − BKC is not Schur-stable.
H2Evaluation evaluate_h2(const H2Problem& problem, const Eigen::MatrixXd& K,
                         bool with_gradient = true);

/// Why minimize_structured_h2() stopped.
enum class H2Stop {
  kGradient,       ///< relative gradient norm ≤ gradient_tol: first-order optimal
  kMaxIterations,  ///< max_iterations reached
  kNoProgress,     ///< the line search found no decrease (at the limit of the arithmetic)
  kTimeLimit,      ///< time_limit_s reached
  kRadiusReached,  ///< the spectral radius fell below stop_below_radius (a stabilization stage)
  /// stall_iterations iterations lowered neither the cost by more than stall_tol (relative) nor
  /// the best relative gradient by 10 %: the iterate is at the limit of the arithmetic (the
  /// gradient tolerance is below what the evaluation's rounding lets it reach).
  kStalled,
};
/// "relative gradient", "max iterations", "no progress", "time limit", "radius reached",
/// "stalled".
std::string to_string(H2Stop stop);

/// One accepted iteration of minimize_structured_h2() (for StructuredH2Options::on_iteration).
struct H2IterationInfo {
  int iteration = 0;               ///< 1, 2, ...
  double cost_ratio = 0.0;         ///< J / J(K0)
  double relative_gradient = 0.0;  ///< at the new iterate
  double step = 0.0;               ///< the accepted step length t along the search direction
  int evaluations = 0;             ///< evaluations so far
  int trials = 0;                  ///< evaluations of this iteration's line search
  int rejected_outside_disc = 0;   ///< so far
  bool curvature_update = false;   ///< the quasi-Newton matrix was updated (sᵀy > 0)
  double spectral_radius = 0.0;
  double elapsed_s = 0.0;
};

/// Options of minimize_structured_h2().
struct StructuredH2Options {
  double gradient_tol = 1e-6;  ///< stop when ‖∇_K̂ J‖_F ‖K̂‖_F / J ≤ this (scaled gains K̂)
  int max_iterations = 5000;   ///< BFGS iterations
  double time_limit_s = 60.0;  ///< wall time
  double armijo_c = 1e-4;      ///< sufficient decrease J(K + t p) ≤ J + c t ∇Jᵀp
  double wolfe_c = 0.9;        ///< curvature |∇J(K + t p)ᵀp| ≤ c |∇Jᵀp| (strong Wolfe)
  int max_backtracks = 60;     ///< trial steps of one line search before it gives up
  /// The rounding band of the cost, relative: a trial whose cost is within cost_noise·J of the
  /// current one is judged by its slope (Hager-Zhang approximate Wolfe), not by its cost.
  double cost_noise = 1e-10;
  /// The "stalled" stop: after this many iterations without a relative cost decrease above
  /// stall_tol and without lowering the best relative gradient by 10 % (0: off).
  int stall_iterations = 50;
  double stall_tol = 1e-11;
  /// Start BFGS from the inverse of the Gauss-Newton (Anderson-Moore) metric
  /// 2 (R + BᵀLB) ⊗ C P Cᵀ on the free gains, not from a scaled identity.
  bool gauss_newton_start = true;
  /// > 0: also stop as soon as an iterate's closed-loop spectral radius is below this (the
  /// stages of stabilize_structured(); 0: off).
  double stop_below_radius = 0.0;
  /// stabilize_structured(): the wall time of all its stages together (s); past it the
  /// stabilization gives up with an InfeasibleError saying so.
  double stabilize_time_limit_s = 20.0;
  /// Called after every accepted iteration (profiling, tests); empty: not called.
  std::function<void(const H2IterationInfo&)> on_iteration;
};

/// The optimum and how it was reached.
struct StructuredH2Result {
  Eigen::MatrixXd K;               ///< n×m, zero off the mask
  double cost = 0.0;               ///< J(K)
  double start_cost = 0.0;         ///< J(K0)
  double spectral_radius = 0.0;    ///< of A − BKC, < δ
  double relative_gradient = 0.0;  ///< ‖∇_K̂ J‖_F ‖K̂‖_F / J at K
  int iterations = 0;              ///< BFGS iterations
  int evaluations = 0;             ///< cost evaluations (each: one Schur form, two Lyapunov)
  int rejected_outside_disc = 0;   ///< trial steps refused because ρ ≥ δ (or unstable)
  H2Stop stop = H2Stop::kMaxIterations;
  double solve_ms = 0.0;  ///< wall time
};

/// Minimizes J over the gains free in problem.mask, from K0 (n×m, zero off the mask, closed
/// loop inside the δ-disc). The result is never worse than K0. Throws ConfigError on bad sizes,
/// a K0 off the mask, a K0 whose closed loop is not inside the δ-disc, or bad options;
/// SolverError if a Lyapunov solve fails its check.
StructuredH2Result minimize_structured_h2(const H2Problem& problem, const Eigen::MatrixXd& K0,
                                          const StructuredH2Options& options = {});

/// A gain on the structure whose closed loop is inside the δ-disc, from a K0 that is not (e.g. the
/// per-joint LQR on a strongly coupled chain): γ-continuation. Each stage scales the problem to
/// (A/γ, B/γ) with γ = 1.001 ρ(A − BK C), where K is strictly stable, and minimizes its H2 cost
/// (which grows without bound as ρ approaches γ, so the optimum pulls the slow modes in) until
/// ρ(A − BKC) < δ or the stage's own optimum; at most `max_stages` stages. Returns the gain and
/// counts the stages and iterations in `stages`/`iterations`. Throws InfeasibleError with the
/// last radius when the stages stop making progress, after max_stages or after
/// options.stabilize_time_limit_s.
Eigen::MatrixXd stabilize_structured(const H2Problem& problem, Eigen::MatrixXd K0,
                                     const StructuredH2Options& options, int& stages,
                                     int& iterations, int max_stages = 40);

}  // namespace jointnet::designer
