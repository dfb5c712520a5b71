#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace jointnet::cli {

/// The robot description used when `--robot` is not given: models/compact_arm.yaml of the source
/// tree (or of the installed share folder).
std::string default_robot_path();

/// Each subcommand registers itself on the top-level app; its callback runs the command and
/// throws std::exception with a user-facing message on failure (main() prints it, exits 1).
void add_model_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_design_command(CLI::App& app);
void add_run_command(CLI::App& app);
/// `jointnet agent|plant|designer ...`: run the node executables (same flags), for multi-host use.
void add_node_commands(CLI::App& app);
/// `jointnet swap`: check new gains and swap them into the running system (issue 5).
void add_swap_command(CLI::App& app);
/// `jointnet bench latency|delay`: the measurement experiments (issue 6). `add_bench_command`
/// creates the `bench` parent and registers both; `add_bench_delay_command` adds `bench delay`.
void add_bench_command(CLI::App& app);
void add_bench_delay_command(CLI::App& bench);

}  // namespace jointnet::cli
