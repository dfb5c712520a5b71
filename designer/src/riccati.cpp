#include "jointnet/designer/riccati.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "jointnet/designer/errors.hpp"

extern "C" void dgees_(const char* jobvs, const char* sort,
                       int (*select)(const double*, const double*), const int* n, double* a,
                       const int* lda, int* sdim, double* wr, double* wi, double* vs,
                       const int* ldvs, double* work, const int* lwork, int* bwork, int* info);
extern "C" void dgemm_(const char* transa, const char* transb, const int* m, const int* n,
                       const int* k, const double* alpha, const double* a, const int* lda,
                       const double* b, const int* ldb, const double* beta, double* c,
                       const int* ldc);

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

/// The diagonal blocks of a quasi upper triangular T (real Schur form): (first index, size 1 or
/// 2), a 2×2 block wherever the subdiagonal entry is not zero. Throws SolverError if two such
/// entries touch (not a real Schur form).
std::vector<std::pair<Eigen::Index, Eigen::Index>> diagonal_blocks(const Eigen::MatrixXd& T) {
  const Eigen::Index N = T.rows();
  std::vector<std::pair<Eigen::Index, Eigen::Index>> blocks;
  for (Eigen::Index i = 0; i < N;) {
    const bool pair = i + 1 < N && T(i + 1, i) != 0.0;
    if (pair && i + 2 < N && T(i + 2, i + 1) != 0.0)
      throw SolverError("real Schur form: two touching 2x2 blocks at row " + std::to_string(i), 1);
    blocks.emplace_back(i, pair ? 2 : 1);
    i += pair ? 2 : 1;
  }
  return blocks;
}

/// V ← T V for a quasi upper triangular T (its upper triangle and the subdiagonal of its 2×2
/// blocks), without the zeros below.
Eigen::MatrixXd quasi_upper_times(const Eigen::MatrixXd& T,
                                  const std::vector<std::pair<Eigen::Index, Eigen::Index>>& blocks,
                                  const Eigen::MatrixXd& V) {
  Eigen::MatrixXd out = T.triangularView<Eigen::Upper>() * V;
  for (const auto& [s, b] : blocks)
    if (b == 2) out.row(s + 1) += T(s + 1, s) * V.row(s);
  return out;
}

/// X = T X Tᵀ + C for a real quasi upper triangular T (the real Schur form, 1×1 and 2×2 diagonal
/// blocks, spectral radius < 1), in real arithmetic: block column by block column from the last
/// (Kitagawa's recursion), each a back substitution by row blocks. For block column J (columns
/// of X_J, S = T_JJᵀ): X_J − T X_J S = C_J + T Σ_{L>J} X_L T_JLᵀ; for its row block K,
/// X_K − T_KK X_K S = (that right-hand side)_K + Σ_{M>K} T_KM X_M S, a system of at most 4
/// unknowns, (I − Sᵀ ⊗ T_KK) vec X_K = vec r.
Eigen::MatrixXd stein_quasi_upper(const Eigen::MatrixXd& T, const Eigen::MatrixXd& C) {
  const Eigen::Index N = T.rows();
  const auto blocks = diagonal_blocks(T);
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(N, N);
  using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 4, 4>;
  for (auto jb = blocks.rbegin(); jb != blocks.rend(); ++jb) {
    const auto [sj, bj] = *jb;
    const Eigen::Index m = N - sj - bj;
    Eigen::MatrixXd rhs = C.middleCols(sj, bj);
    if (m > 0) {
      const Eigen::MatrixXd V = X.rightCols(m) * T.block(sj, sj + bj, bj, m).transpose();
      rhs += quasi_upper_times(T, blocks, V);
    }
    const Small S = T.block(sj, sj, bj, bj).transpose();
    for (auto kb = blocks.rbegin(); kb != blocks.rend(); ++kb) {
      const auto [sk, bk] = *kb;
      if (bk == 1 && bj == 1) {
        X(sk, sj) = rhs(sk, 0) / (1.0 - S(0, 0) * T(sk, sk));
      } else {
        const Small Tkk = T.block(sk, sk, bk, bk);
        // (I − Sᵀ ⊗ T_KK) vec X_K = vec r_K, column-major vec.
        const Eigen::Index q = bk * bj;
        Small M = Small::Identity(q, q);
        for (Eigen::Index c = 0; c < bj; ++c)
          for (Eigen::Index d = 0; d < bj; ++d) M.block(c * bk, d * bk, bk, bk) -= S(d, c) * Tkk;
        Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1> r(q);
        for (Eigen::Index c = 0; c < bj; ++c) r.segment(c * bk, bk) = rhs.block(sk, c, bk, 1);
        const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1> x = M.partialPivLu().solve(r);
        for (Eigen::Index c = 0; c < bj; ++c) X.block(sk, sj + c, bk, 1) = x.segment(c * bk, bk);
      }
      // The rows above: a rank-b_K update, coefficient-wise (a GEMM's packing costs more here).
      if (sk > 0) {
        const Small Y = X.block(sk, sj, bk, bj) * S;
        rhs.topRows(sk).noalias() += T.block(0, sk, sk, bk).lazyProduct(Y);
      }
    }
  }
  return X;
}

/// op(A) op(B) by BLAS dgemm (OpenBLAS's kernels: 3-4x Eigen's own product at 160 states in
/// this build, which targets baseline x86-64).
Eigen::MatrixXd product(const Eigen::MatrixXd& A, bool ta, const Eigen::MatrixXd& B, bool tb) {
  const int m = static_cast<int>(ta ? A.cols() : A.rows());
  const int k = static_cast<int>(ta ? A.rows() : A.cols());
  const int n = static_cast<int>(tb ? B.rows() : B.cols());
  Eigen::MatrixXd C(m, n);
  if (m == 0 || n == 0) return C;
  if (k == 0) return Eigen::MatrixXd::Zero(m, n);
  const int lda = std::max<int>(1, static_cast<int>(A.rows()));
  const int ldb = std::max<int>(1, static_cast<int>(B.rows()));
  const double one = 1.0, zero = 0.0;
  const char a = ta ? 'T' : 'N', b = tb ? 'T' : 'N';
  dgemm_(&a, &b, &m, &n, &k, &one, A.data(), &lda, B.data(), &ldb, &zero, C.data(), &m);
  return C;
}

/// Uᵀ X U (to_schur) or U X Uᵀ.
Eigen::MatrixXd congruence(const Eigen::MatrixXd& U, const Eigen::MatrixXd& X, bool to_schur) {
  return to_schur ? product(product(U, true, X, false), false, U, false)
                  : product(product(U, false, X, false), false, U, true);
}

double relative_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& X,
                         const Eigen::MatrixXd& W, bool transposed) {
  const Eigen::MatrixXd AXA = congruence(A, X, transposed);
  const double scale = std::max({X.norm(), W.norm(), 1e-300});
  return (X - AXA - W).norm() / scale;
}

/// The real Schur form A = U T Uᵀ (T quasi upper triangular, U orthogonal), checked, with its
/// spectral radius (< 1 or InfeasibleError).
struct SchurForm {
  Eigen::MatrixXd T, U;
  double rho = 0.0;
};

SchurForm schur_form(const Eigen::MatrixXd& A, const char* what) {
  // LAPACK's dgees (blocked Hessenberg reduction, multishift QR with aggressive early deflation):
  // 2-5x Eigen's RealSchur from 80 states up.
  SchurForm f{A, Eigen::MatrixXd(A.rows(), A.cols()), 0.0};
  if (!A.allFinite()) {  // not a closed loop: taken as unstable
    f.rho = std::numeric_limits<double>::infinity();
    return f;
  }
  const int n = static_cast<int>(A.rows());
  int sdim = 0, info = 0, lwork = -1;
  std::vector<double> wr(static_cast<std::size_t>(n)), wi(static_cast<std::size_t>(n));
  double query = 0.0;
  const char jobvs = 'V', sort = 'N';
  dgees_(&jobvs, &sort, nullptr, &n, f.T.data(), &n, &sdim, wr.data(), wi.data(), f.U.data(), &n,
         &query, &lwork, nullptr, &info);
  lwork = std::max(1, static_cast<int>(query));
  std::vector<double> work(static_cast<std::size_t>(lwork));
  if (info == 0)
    dgees_(&jobvs, &sort, nullptr, &n, f.T.data(), &n, &sdim, wr.data(), wi.data(), f.U.data(), &n,
           work.data(), &lwork, nullptr, &info);
  if (info != 0) {
    throw SolverError(std::string(what) + ": Schur decomposition (LAPACK dgees) failed, info " +
                          std::to_string(info),
                      1);
  }
  if (n > 2) f.T.bottomLeftCorner(n - 2, n - 2).triangularView<Eigen::Lower>().setZero();
  (void)diagonal_blocks(f.T);  // checks the quasi-triangular form
  for (std::size_t i = 0; i < wr.size(); ++i) f.rho = std::max(f.rho, std::hypot(wr[i], wi[i]));
  if (!std::isfinite(f.rho)) f.rho = std::numeric_limits<double>::infinity();
  return f;
}

/// The largest spectral radius taken as stable: 1 less the eigenvalues' rounding error
/// (≈ 100 ε ‖A‖_F), so that a marginal mode (an integrator, |λ| = 1 exactly) is never taken as
/// stable because the Schur form rounded it to 1 − 2e-16.
double stable_radius_limit(const Eigen::MatrixXd& A) {
  return 1.0 - 100.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, A.norm());
}

[[noreturn]] void throw_not_stable(const char* what, double rho) {
  std::ostringstream os;
  os << what << ": the closed loop is not stable (spectral radius " << rho
     << " >= 1), so the steady-state covariance does not exist";
  throw InfeasibleError(os.str());
}

SchurForm stable_schur(const Eigen::MatrixXd& A, const char* what) {
  SchurForm f = schur_form(A, what);
  if (!(f.rho < stable_radius_limit(A))) throw_not_stable(what, f.rho);
  return f;
}

Eigen::MatrixXd symmetric_back(const Eigen::MatrixXd& U, const Eigen::MatrixXd& Xt) {
  const Eigen::MatrixXd X = congruence(U, Xt, false);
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

/// The complex Schur form of A (Eigen), checked, with its spectral radius (< 1 or
/// InfeasibleError): the single Lyapunov solves and the DARE, as before session 8.
struct ComplexSchurForm {
  Eigen::MatrixXcd T, U;
  double rho = 0.0;
};

ComplexSchurForm complex_schur_form(const Eigen::MatrixXd& A, const char* what) {
  Eigen::ComplexSchur<Eigen::MatrixXd> schur(A);
  if (schur.info() != Eigen::Success) {
    throw SolverError(std::string(what) + ": Schur decomposition did not converge", 1);
  }
  ComplexSchurForm f{schur.matrixT(), schur.matrixU(), 0.0};
  for (Eigen::Index i = 0; i < f.T.rows(); ++i) f.rho = std::max(f.rho, std::abs(f.T(i, i)));
  if (!std::isfinite(f.rho)) f.rho = std::numeric_limits<double>::infinity();
  return f;
}

ComplexSchurForm complex_stable_schur(const Eigen::MatrixXd& A, const char* what) {
  ComplexSchurForm f = complex_schur_form(A, what);
  if (!(f.rho < 1.0)) throw_not_stable(what, f.rho);
  return f;
}

Eigen::MatrixXd real_symmetric(const Eigen::MatrixXcd& U, const Eigen::MatrixXcd& Xt) {
  const Eigen::MatrixXd X = (U * Xt * U.adjoint()).real();
  return 0.5 * (X + X.transpose());
}

}  // namespace

Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& W) {
  check_square_pair("solve_discrete_lyapunov", A, W);
  const ComplexSchurForm f = complex_stable_schur(A, "solve_discrete_lyapunov");
  return real_symmetric(f.U, stein_upper(f.T, f.U.adjoint() * W.cast<cd>() * f.U));
}

LyapunovSolution solve_discrete_lyapunov_checked(const Eigen::MatrixXd& A, const Eigen::MatrixXd& W,
                                                 double tol) {
  check_square_pair("solve_discrete_lyapunov", A, W);
  const ComplexSchurForm f = complex_stable_schur(A, "solve_discrete_lyapunov");
  LyapunovSolution s;
  s.X = real_symmetric(f.U, stein_upper(f.T, f.U.adjoint() * W.cast<cd>() * f.U));
  s.spectral_radius = f.rho;
  s.relative_residual = relative_residual(A, s.X, W, false);
  check_residual("solve_discrete_lyapunov", s.relative_residual, tol);
  return s;
}

LyapunovSolution solve_closed_loop_covariance(const Eigen::MatrixXd& Acl, const Eigen::MatrixXd& W,
                                              double tol) {
  check_square_pair("solve_closed_loop_covariance", Acl, W);
  const SchurForm f = stable_schur(Acl, "solve_closed_loop_covariance");
  LyapunovSolution s;
  s.X = symmetric_back(f.U, stein_quasi_upper(f.T, congruence(f.U, W, true)));
  s.spectral_radius = f.rho;
  s.relative_residual = relative_residual(Acl, s.X, W, false);
  check_residual("solve_closed_loop_covariance", s.relative_residual, tol);
  return s;
}

namespace {

LyapunovPair gramians_of(const SchurForm& f, const Eigen::MatrixXd& Acl, const Eigen::MatrixXd& Wc,
                         const Eigen::MatrixXd& Wo, double tol) {
  LyapunovPair out;
  out.spectral_radius = f.rho;
  out.P = symmetric_back(f.U, stein_quasi_upper(f.T, congruence(f.U, Wc, true)));
  // L̃ = Tᵀ L̃ T + Uᵀ W_o U. With the flip F (reversed index order), T2 = F Tᵀ F is quasi upper
  // triangular and X = F L̃ F solves X = T2 X T2ᵀ + F Uᵀ W_o U F.
  const Eigen::MatrixXd T2 = f.T.transpose().reverse();
  const Eigen::MatrixXd C2 = congruence(f.U, Wo, true).reverse();
  const Eigen::MatrixXd Lt = stein_quasi_upper(T2, C2).reverse();
  out.L = symmetric_back(f.U, Lt);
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
  if (!(f.rho < std::min(radius_limit, stable_radius_limit(Acl)))) {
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
