#include "jointnet/designer/augmented_model.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>

#include "jointnet/designer/errors.hpp"

namespace jointnet::designer {
namespace {

std::string dims(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

Eigen::MatrixXd permute_square(const Eigen::MatrixXd& M, const std::vector<int>& perm) {
  const int N = static_cast<int>(perm.size());
  Eigen::MatrixXd out(N, N);
  for (int r = 0; r < N; ++r) {
    for (int c = 0; c < N; ++c) out(r, c) = M(perm[r], perm[c]);
  }
  return out;
}

Eigen::MatrixXd permute_rows(const Eigen::MatrixXd& M, const std::vector<int>& perm) {
  Eigen::MatrixXd out(M.rows(), M.cols());
  for (int r = 0; r < static_cast<int>(perm.size()); ++r) out.row(r) = M.row(perm[r]);
  return out;
}

}  // namespace

std::vector<int> per_joint_permutation(int n) {
  std::vector<int> perm(static_cast<std::size_t>(kStatesPerJoint * n));
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < kStatesPerJoint; ++c) {
      perm[static_cast<std::size_t>(per_joint_index(i, c))] = c * n + i;
    }
  }
  return perm;
}

AugmentedModel augment(const Eigen::MatrixXd& F, const Eigen::MatrixXd& H,
                       const DesignWeights& weights, double period_s,
                       const Eigen::MatrixXd& F_minus_I) {
  if (F.rows() == 0 || F.rows() != F.cols() || F.rows() % 4 != 0) {
    throw ConfigError("augment: F must be square 4n x 4n ([q; qd; theta; thetad]), got " + dims(F));
  }
  const int n = static_cast<int>(F.rows() / 4);
  if (H.rows() != 4 * n || H.cols() != n) {
    throw ConfigError("augment: H must be " + std::to_string(4 * n) + "x" + std::to_string(n) +
                      " for F " + dims(F) + ", got " + dims(H));
  }
  if (!F.allFinite() || !H.allFinite()) throw ConfigError("augment: F or H has a NaN/inf entry");
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    std::ostringstream os;
    os << "augment: period_s must be finite and > 0, got " << period_s;
    throw ConfigError(os.str());
  }
  Eigen::MatrixXd FmI = F_minus_I;
  if (FmI.size() == 0) {
    FmI = F - Eigen::MatrixXd::Identity(4 * n, 4 * n);
  } else if (FmI.rows() != F.rows() || FmI.cols() != F.cols() || !FmI.allFinite()) {
    throw ConfigError("augment: F_minus_I must be finite and " + dims(F) + ", got " + dims(FmI));
  }
  validate_weights(weights, n);

  const int N = 5 * n;
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, 4 * n);
  const int offset = weights.integrator == IntegratorOn::kMotorPosition ? 2 * n : 0;
  for (int i = 0; i < n; ++i) E(i, offset + i) = 1.0;

  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N, N);
  A.topLeftCorner(4 * n, 4 * n) = F;
  A.bottomLeftCorner(n, 4 * n) = -E;
  A.bottomRightCorner(n, n).setIdentity();
  Eigen::MatrixXd AmI = Eigen::MatrixXd::Zero(N, N);
  AmI.topLeftCorner(4 * n, 4 * n) = FmI;
  AmI.bottomLeftCorner(n, 4 * n) = -E;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(N, n);
  B.topRows(4 * n) = H;
  Eigen::MatrixXd Br = Eigen::MatrixXd::Zero(N, n);
  Br.bottomRows(n).setIdentity();

  const std::vector<int> perm = per_joint_permutation(n);
  AugmentedModel m;
  m.num_joints = n;
  m.period_s = period_s;
  m.A = permute_square(A, perm);
  m.A_minus_I = permute_square(AmI, perm);
  m.B = permute_rows(B, perm);
  m.Br = permute_rows(Br, perm);
  m.Q = permute_square(weights.Q, perm);
  m.R = weights.R;
  m.beta = weights.beta;
  m.delta = weights.delta;
  m.integrator = weights.integrator;
  return m;
}

double check_controllable(const AugmentedModel& model, double tol) {
  const int N = model.num_states();
  const int m = static_cast<int>(model.B.cols());
  // Balance: scale each state so that its row of [A - I, B] has unit norm (columns of A scaled
  // inversely keep the eigenvalues).
  Eigen::VectorXd d(N);
  for (int i = 0; i < N; ++i) {
    const double r = std::sqrt(model.A_minus_I.row(i).squaredNorm() + model.B.row(i).squaredNorm());
    d(i) = r > 0.0 ? 1.0 / r : 1.0;
  }
  const Eigen::MatrixXd As = d.asDiagonal() * model.A * d.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd Bs = d.asDiagonal() * model.B;
  Eigen::EigenSolver<Eigen::MatrixXd> es(As, false);
  if (es.info() != Eigen::Success) {
    throw SolverError("check_controllable: eigenvalue computation did not converge", 1);
  }
  std::vector<std::complex<double>> lambdas;
  for (int i = 0; i < N; ++i) {
    const std::complex<double> l = es.eigenvalues()(i);
    if (l.imag() < 0.0) continue;
    bool dup = false;
    for (const auto& o : lambdas) dup = dup || std::abs(o - l) < 1e-9;
    if (!dup) lambdas.push_back(l);
  }
  double worst = std::numeric_limits<double>::infinity();
  std::complex<double> worst_l;
  Eigen::MatrixXcd M(N, N + m);
  M.rightCols(m) = Bs.cast<std::complex<double>>();
  const double scale = std::sqrt(As.squaredNorm() + Bs.squaredNorm());
  for (const auto& l : lambdas) {
    M.leftCols(N) = As.cast<std::complex<double>>();
    M.leftCols(N).diagonal().array() -= l;
    // Rank-revealing QR of [A - zI, B]^H: its last diagonal entry estimates σ_min.
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXcd> qr(M.adjoint());
    const double smin = std::abs(qr.matrixQR()(N - 1, N - 1)) / scale;
    if (smin < worst) {
      worst = smin;
      worst_l = l;
    }
  }
  if (worst < tol) {
    std::ostringstream os;
    os << "the model is not controllable: the mode at z = " << worst_l.real()
       << (worst_l.imag() >= 0 ? "+" : "") << worst_l.imag() << "i (|z| = " << std::abs(worst_l)
       << ") cannot be moved by the inputs (PBH test: relative smallest singular value of "
          "[A - zI, B] is "
       << worst << " < " << tol << ")";
    throw InfeasibleError(os.str());
  }
  return worst;
}

}  // namespace jointnet::designer
