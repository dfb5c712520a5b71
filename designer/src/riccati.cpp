#include "jointnet/designer/riccati.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <complex>
#include <sstream>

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

Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& W) {
  const int N = static_cast<int>(A.rows());
  if (A.cols() != N || W.rows() != N || W.cols() != N) {
    throw ConfigError("solve_discrete_lyapunov: A and W must be square and of the same size, got " +
                      std::to_string(A.rows()) + "x" + std::to_string(A.cols()) + " and " +
                      std::to_string(W.rows()) + "x" + std::to_string(W.cols()));
  }
  Eigen::ComplexSchur<Eigen::MatrixXd> schur(A);
  if (schur.info() != Eigen::Success) {
    throw SolverError("solve_discrete_lyapunov: Schur decomposition did not converge", 1);
  }
  const Eigen::MatrixXcd& T = schur.matrixT();
  const Eigen::MatrixXcd& U = schur.matrixU();
  double rho = 0.0;
  for (int i = 0; i < N; ++i) rho = std::max(rho, std::abs(T(i, i)));
  if (!(rho < 1.0)) {
    std::ostringstream os;
    os << "solve_discrete_lyapunov: the closed loop is not stable (spectral radius " << rho
       << " >= 1), so the steady-state covariance does not exist";
    throw InfeasibleError(os.str());
  }
  const Eigen::MatrixXcd Wt = U.adjoint() * W.cast<cd>() * U;
  Eigen::MatrixXcd X = Eigen::MatrixXcd::Zero(N, N);
  Eigen::VectorXcd v(N);
  Eigen::VectorXcd rhs(N);
  Eigen::MatrixXcd M(N, N);
  for (int j = N - 1; j >= 0; --j) {
    v.setZero();
    for (int l = j + 1; l < N; ++l) v += X.col(l) * std::conj(T(j, l));
    rhs = Wt.col(j) + T.triangularView<Eigen::Upper>() * v;
    // (I - conj(t_jj) T) x = rhs, upper triangular.
    M = -std::conj(T(j, j)) * T.triangularView<Eigen::Upper>().toDenseMatrix();
    M.diagonal().array() += 1.0;
    X.col(j) = M.triangularView<Eigen::Upper>().solve(rhs);
  }
  Eigen::MatrixXd Xr = (U * X * U.adjoint()).real();
  return 0.5 * (Xr + Xr.transpose());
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
