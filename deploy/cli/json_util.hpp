#pragma once
/// JSON helpers shared by the subcommands.

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace jointnet::cli {

/// A matrix as row-major nested arrays: [[m00, m01, ...], [m10, ...], ...].
inline nlohmann::json to_json(const Eigen::MatrixXd& m) {
  auto rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    auto row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace jointnet::cli
