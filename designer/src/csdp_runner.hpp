#pragma once
// Internal: a linear matrix inequality problem in "dual" form, solved on CSDP in a child process.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace jointnet::designer::detail {

/// One entry (i ≤ j, 0-based, within block `block`) of a symmetric coefficient matrix.
struct SdpEntry {
  int block;
  int i;
  int j;
  double v;
};

/// minimize cᵀy  subject to  F0 + Σ_k y_k F_k ⪰ 0, with every F block-diagonal of block_sizes.
/// Entries may repeat (they are summed) and must lie in the upper triangle.
struct SdpProblem {
  std::vector<int> block_sizes;
  std::vector<SdpEntry> F0;
  std::vector<std::vector<SdpEntry>> F;  ///< one list per variable
  Eigen::VectorXd c;
};

struct CsdpParams {
  double tolerance = 1e-8;
  int max_iterations = 100;
  double timeout_s = 120.0;
};

struct SdpSolution {
  int code = -1;      ///< easy_sdp's return value
  Eigen::VectorXd y;  ///< the decision variables
  double primal_objective = 0.0;
  double dual_objective = 0.0;
  int iterations = 0;
  double solve_ms = 0.0;  ///< wall time from fork to the child's exit
  double child_ms = 0.0;  ///< time inside the child (data structures + easy_sdp)
  std::string output;     ///< CSDP's stdout
};

/// Solves on CSDP (easy_sdp) in a forked child: see lmi_design.hpp for why. Throws SolverError
/// if the child exits without a result (CSDP called exit(), crashed, or timed out) and
/// ConfigError on a malformed problem (indices out of range, lower-triangle entries, NaN).
SdpSolution solve_sdp_csdp(const SdpProblem& problem, const CsdpParams& params);

}  // namespace jointnet::designer::detail
