# jointnet::deploy: the launcher (runs an experiment as separate processes over DDS) and what it
# computes from a run (metrics, percentiles, reports); the computations are testable alone.
add_library(jointnet_deploy src/metrics.cpp src/latency.cpp src/experiment.cpp src/process.cpp src/report.cpp
                            src/launcher.cpp src/delay_sweep.cpp)
add_library(jointnet::deploy ALIAS jointnet_deploy)
target_include_directories(jointnet_deploy PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                  $<INSTALL_INTERFACE:include>)
target_link_libraries(jointnet_deploy PUBLIC jointnet::agents jointnet::runtime jointnet::dds nlohmann_json::nlohmann_json
                                      PRIVATE jointnet::designer Eigen3::Eigen yaml-cpp jointnet_warnings)
# The launcher finds deploy/plot/*.py in the source tree.
target_compile_definitions(jointnet_deploy PRIVATE JOINTNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The `jointnet` command: one executable, one subcommand per file in cli/.
add_executable(jointnet
  cli/main.cpp
  cli/model_command.cpp
  cli/simulate_command.cpp
  cli/design_command.cpp
  cli/run_command.cpp
  cli/node_commands.cpp
  cli/swap_command.cpp
  cli/bench_command.cpp
  cli/bench_delay_command.cpp
)
target_include_directories(jointnet PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(jointnet PRIVATE jointnet::plant jointnet::designer jointnet::deploy jointnet::dds CLI11::CLI11
                                       nlohmann_json::nlohmann_json jointnet_warnings)
target_compile_definitions(jointnet PRIVATE JOINTNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(TARGETS jointnet RUNTIME DESTINATION bin)
