// jointnet: the command-line entry point. Each subcommand lives in its own file.
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>

#include "commands.hpp"

namespace jointnet::cli {

std::string default_robot_path() {
  if (const char* env = std::getenv("JOINTNET_ROBOT")) return env;
  const std::filesystem::path in_tree =
      std::filesystem::path(JOINTNET_SOURCE_DIR) / "models" / "compact_arm.yaml";
  if (std::filesystem::exists(in_tree)) return in_tree.string();
  return "models/compact_arm.yaml";
}

}  // namespace jointnet::cli

int main(int argc, char** argv) {
  CLI::App app{"jointnet: networked, decentralized control for compliant robot arms"};
  app.require_subcommand(1);
  jointnet::cli::add_model_command(app);
  jointnet::cli::add_simulate_command(app);
  jointnet::cli::add_design_command(app);
  jointnet::cli::add_run_command(app);
  jointnet::cli::add_node_commands(app);
  jointnet::cli::add_swap_command(app);
  jointnet::cli::add_bench_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "jointnet: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
