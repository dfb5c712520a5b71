#include "jointnet/designer/riccati.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <string>

#include "jointnet/designer/errors.hpp"

namespace jointnet::designer {
namespace {

using cd = std::complex<double>;

double spectral_radius_of(const Eigen::MatrixXd& A) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  if (es.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

Eigen::MatrixXd dare_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                              const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                              const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd BtX = B.transpose() * X;
  const Eigen::MatrixXd S = R + BtX * B;
  const Eigen::MatrixXd BtXA = BtX * A;
  return A.transpose() * X * A - X - BtXA.transpose() * S.ldlt().solve(BtXA) + Q;
}

Eigen::MatrixXd gain_of(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& R, const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd BtX = B.transpose() * X;
  return (R + BtX * B).ldlt().solve(BtX * A);
}

}  // namespace

namespace {

void check_square_pair(const char* what, const Eigen::MatrixXd& A, const Eigen::MatrixXd& W) {
  const auto N = A.rows();
  if (A.cols() != N || W.rows() != N || W.cols() != N) {
    throw ConfigError(std::string(what) + ": A and W must be square and of the same size, got " +
                      std::to_string(A.rows()) + "x" + std::to_string(A.cols()) + " and " +
                      std::to_string(W.rows()) + "x" + std::to_string(W.cols()));
  }
}

/// X = T X Tᴴ + C for an upper-triangular T with |t_jj| < 1, column by column from the last
/// (Kitagawa): (I − conj(t_jj) T) x_j = C_j + T Σ_{l>j} x_l conj(t_jl), each a back substitution
/// by columns of T (contiguous).
Eigen::MatrixXcd stein_upper(const Eigen::MatrixXcd& T, const Eigen::MatrixXcd& C) {
  const Eigen::Index N = T.rows();
  Eigen::MatrixXcd X = Eigen::MatrixXcd::Zero(N, N);
  Eigen::VectorXcd v(N), b(N);
  for (Eigen::Index j = N - 1; j >= 0; --j) {
    const Eigen::Index m = N - j - 1;
    if (m > 0) {
      v.noalias() = X.rightCols(m) * T.row(j).tail(m).adjoint();
      b.noalias() = T.triangularView<Eigen::Upper>() * v;
      b += C.col(j);
    } else {
      b = C.col(j);
    }
    const cd c = std::conj(T(j, j));
    for (Eigen::Index k = N - 1; k >= 0; --k) {
      const cd xk = b(k) / (1.0 - c * T(k, k));
      X(k, j) = xk;
      if (k > 0) b.head(k) += (c * xk) * T.col(k).head(k);
    }
  }
  return X;
}

double relative_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& X,
                         const Eigen::MatrixXd& W, bool transposed) {
  const Eigen::MatrixXd AXA =
      transposed ? Eigen::MatrixXd(A.transpose() * X * A) : Eigen::MatrixXd(A * X * A.transpose());
  const double scale = std::max({X.norm(), W.norm(), 1e-300});
  return (X - AXA - W).norm() / scale;
}

/// The complex Schur form of A, checked, with its spectral radius (< 1 or InfeasibleError).
struct SchurForm {
  Eigen::MatrixXcd T, U;
  double rho = 0.0;
};

SchurForm schur_form(const Eigen::MatrixXd& A, const char* what) {
  Eigen::ComplexSchur<Eigen::MatrixXd> schur(A);
  if (schur.info() != Eigen::Success) {
    throw SolverError(std::string(what) + ": Schur decomposition did not converge", 1);
  }
  SchurForm f{schur.matrixT(), schur.matrixU(), 0.0};
  for (Eigen::Index i = 0; i < f.T.rows(); ++i) f.rho = std::max(f.rho, std::abs(f.T(i, i)));
  if (!std::isfinite(f.rho)) f.rho = std::numeric_limits<double>::infinity();
  return f;
}

SchurForm stable_schur(const Eigen::MatrixXd& A, const char* what) {
  SchurForm f = schur_form(A, what);
  if (!(f.rho < 1.0)) {
    std::ostringstream os;
    os << what << ": the closed loop is not stable (spectral radius " << f.rho
       << " >= 1), so the steady-state covariance does not exist";
    throw InfeasibleError(os.str());
  }
  return f;
}

Eigen::MatrixXd real_symmetric(const Eigen::MatrixXcd& U, const Eigen::MatrixXcd& Xt) {
  const Eigen::MatrixXd X = (U * Xt * U.adjoint()).real();
  return 0.5 * (X + X.transpose());
}

void check_residual(const char* what, double r, double tol) {
  if (!(r <= tol)) {
    std::ostringstream os;
    os << what << ": relative residual " << r << " above tolerance " << tol
       << " (the Lyapunov equation is too ill-conditioned for double precision)";
    throw SolverError(os.str(), 3);
  }
}

}  // namespace

Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& W) {
  check_square_pair("solve_discrete_lyapunov", A, W);
  const SchurForm f = stable_schur(A, "solve_discrete_lyapunov");
  return real_symmetric(f.U, stein_upper(f.T, f.U.adjoint() * W.cast<cd>() * f.U));
}

LyapunovSolution solve_discrete_lyapunov_checked(const Eigen::MatrixXd& A, const Eigen::MatrixXd& W,
                                                 double tol) {
  check_square_pair("solve_discrete_lyapunov", A, W);
  const SchurForm f = stable_schur(A, "solve_discrete_lyapunov");
  LyapunovSolution s;
  s.X = real_symmetric(f.U, stein_upper(f.T, f.U.adjoint() * W.cast<cd>() * f.U));
  s.spectral_radius = f.rho;
  s.relative_residual = relative_residual(A, s.X, W, false);
  check_residual("solve_discrete_lyapunov", s.relative_residual, tol);
  return s;
}

namespace {

LyapunovPair gramians_of(const SchurForm& f, const Eigen::MatrixXd& Acl, const Eigen::MatrixXd& Wc,
                         const Eigen::MatrixXd& Wo, double tol) {
  LyapunovPair out;
  out.spectral_radius = f.rho;
  out.P = real_symmetric(f.U, stein_upper(f.T, f.U.adjoint() * Wc.cast<cd>() * f.U));
  // L̃ = Tᴴ L̃ T + Uᴴ W_o U. With the flip F (reversed index order), T2 = F Tᴴ F is upper
  // triangular and X = F L̃ F solves X = T2 X T2ᴴ + F Uᴴ W_o U F.
  const Eigen::MatrixXcd T2 = f.T.adjoint().reverse();
  const Eigen::MatrixXcd C2 = (f.U.adjoint() * Wo.cast<cd>() * f.U).reverse();
  const Eigen::MatrixXcd Lt = stein_upper(T2, C2).reverse();
  out.L = real_symmetric(f.U, Lt);
  out.residual_P = relative_residual(Acl, out.P, Wc, false);
  out.residual_L = relative_residual(Acl, out.L, Wo, true);
  check_residual("solve_closed_loop_gramians (P)", out.residual_P, tol);
  check_residual("solve_closed_loop_gramians (L)", out.residual_L, tol);
  return out;
}

}  // namespace

LyapunovPair solve_closed_loop_gramians(const Eigen::MatrixXd& Acl, const Eigen::MatrixXd& Wc,
                                        const Eigen::MatrixXd& Wo, double tol) {
  check_square_pair("solve_closed_loop_gramians", Acl, Wc);
  check_square_pair("solve_closed_loop_gramians", Acl, Wo);
  return gramians_of(stable_schur(Acl, "solve_closed_loop_gramians"), Acl, Wc, Wo, tol);
}

LyapunovPair closed_loop_gramians_within(const Eigen::MatrixXd& Acl, const Eigen::MatrixXd& Wc,
                                         const Eigen::MatrixXd& Wo, double radius_limit,
                                         double tol) {
  check_square_pair("closed_loop_gramians_within", Acl, Wc);
  check_square_pair("closed_loop_gramians_within", Acl, Wo);
  const SchurForm f = schur_form(Acl, "closed_loop_gramians_within");
  if (!(f.rho < std::min(radius_limit, 1.0))) {
    LyapunovPair out;
    out.spectral_radius = f.rho;
    return out;
  }
  return gramians_of(f, Acl, Wc, Wo, tol);
}

DareResult solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, double tol) {
  const int N = static_cast<int>(A.rows());
  const int m = static_cast<int>(B.cols());
  if (A.cols() != N || B.rows() != N || Q.rows() != N || Q.cols() != N || R.rows() != m ||
      R.cols() != m) {
    throw ConfigError("solve_dare: inconsistent dimensions (A " + std::to_string(A.rows()) + "x" +
                      std::to_string(A.cols()) + ", B " + std::to_string(B.rows()) + "x" +
                      std::to_string(B.cols()) + ", Q " + std::to_string(Q.rows()) + "x" +
                      std::to_string(Q.cols()) + ", R " + std::to_string(R.rows()) + "x" +
                      std::to_string(R.cols()) + ")");
  }
  // Structure-preserving doubling: A_k, G_k, H_k with H_k -> X.
  Eigen::MatrixXd Ak = A;
  Eigen::MatrixXd Gk = B * R.ldlt().solve(B.transpose());
  Eigen::MatrixXd Hk = Q;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(N, N);
  DareResult res;
  bool converged = false;
  for (int k = 0; k < 200; ++k) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> W(I + Gk * Hk);
    const Eigen::MatrixXd WiA = W.solve(Ak);  // W⁻¹ A_k
    const Eigen::MatrixXd WiG = W.solve(Gk);  // W⁻¹ G_k
    const Eigen::MatrixXd Hn = Hk + Ak.transpose() * Hk * WiA;
    const Eigen::MatrixXd Gn = Gk + Ak * WiG * Ak.transpose();
    const Eigen::MatrixXd An = Ak * WiA;
    res.doubling_steps = k + 1;
    if (!Hn.allFinite() || !Gn.allFinite() || !An.allFinite()) break;
    const double change = (Hn - Hk).norm() / std::max(1.0, Hn.norm());
    Hk = 0.5 * (Hn + Hn.transpose());
    Gk = 0.5 * (Gn + Gn.transpose());
    Ak = An;
    // Converged when H_k no longer moves and A_k (the doubled closed loop) has died out; Newton
    // refines the result below.
    if ((change < 1e-14 && An.norm() < 1e-6 * std::max(1.0, A.norm())) || An.norm() < 1e-300) {
      converged = true;
      break;
    }
  }
  if (!converged || !Hk.allFinite()) {
    throw InfeasibleError(
        "solve_dare: the Riccati equation has no stabilizing solution (doubling did not "
        "converge after " +
        std::to_string(res.doubling_steps) +
        " steps): the model is not stabilizable or Q does not detect an unstable mode");
  }
  res.X = Hk;
  res.K = gain_of(A, B, R, res.X);
  res.relative_residual = dare_residual(A, B, Q, R, res.X).norm() / std::max(1.0, res.X.norm());
  // Hewer's Newton refinement: X = A_clᵀ X A_cl + Q + Kᵀ R K.
  for (int j = 0; j < 3; ++j) {
    const Eigen::MatrixXd Acl = A - B * res.K;
    if (!(spectral_radius_of(Acl) < 1.0)) break;
    const Eigen::MatrixXd Xn =
        solve_discrete_lyapunov(Acl.transpose(), Q + res.K.transpose() * R * res.K);
    const double r = dare_residual(A, B, Q, R, Xn).norm() / std::max(1.0, Xn.norm());
    if (!(r < res.relative_residual)) break;
    res.X = Xn;
    res.K = gain_of(A, B, R, Xn);
    res.relative_residual = r;
    res.newton_steps = j + 1;
    if (r < 1e-14) break;
  }
  res.spectral_radius = spectral_radius_of(A - B * res.K);
  if (!(res.spectral_radius < 1.0)) {
    std::ostringstream os;
    os << "solve_dare: the Riccati solution does not stabilize the model (closed-loop spectral "
          "radius "
       << res.spectral_radius << "): the model is not stabilizable";
    throw InfeasibleError(os.str());
  }
  if (!(res.relative_residual < tol)) {
    std::ostringstream os;
    os << "solve_dare: residual " << res.relative_residual << " above tolerance " << tol;
    throw SolverError(os.str(), 2);
  }
  return res;
}

}  // namespace jointnet::designer
