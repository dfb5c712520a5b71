#pragma once

#include <filesystem>

namespace jointnet::plant {

/// Writes a synthetic serial chain of `num_joints` revolute series-elastic joints (URDF + YAML,
/// built from the CompAct arm's per-joint parameters, joint axes alternating so that the chain is
/// fully 3-D) into `dir` as chain_<n>.urdf / chain_<n>.yaml, and returns the YAML's path.
/// Used by tests and benchmarks (2..32 joints). Throws ConfigError if num_joints < 1.
std::filesystem::path write_synthetic_chain(const std::filesystem::path& dir, int num_joints);

}  // namespace jointnet::plant
