# deploy/: running the system, and what a run means. One-way dependencies:
#   jointnet (cli/) -> experiments -> launcher -> analysis, node (idl/)
#   jointnet::analysis     the record of a run (trace) and every figure computed from one:
#                          percentiles, loop and per-hop latency, tick timing, step and sine
#                          metrics, stability. A leaf (Eigen, JSON): the plant node uses it for its
#                          own summary, so the plant's JSON, summary.json and every benchmark agree.
#   jointnet::closed_loop  the closed loop in one process without DDS (plant stepper + the agents'
#                          controllers): the reference lockstep runs must equal
#   jointnet::launcher     child processes, find_executable, the nodes' command lines, the
#                          conductor (the launcher's participant: references out, AgentStatus in)
#                          and the phase runner; the plot scripts
#   jointnet::experiments  each experiment a function from an options struct to a result struct:
#                          run, the swap experiment (run --swap-at), bench latency, bench delay,
#                          the live swap (jointnet swap), the design study, the model report and
#                          the open-loop simulation; the run summary and report
#   jointnet::placement    placement files (deploy/placements/), checked against their QoS
#                          profile, and the netns back end: `run --deploy`, `deploy up|down`
#   jointnet::deploy       both of the above (for consumers that want "all of deploy")
#   jointnet               the command line (cli/, one file per subcommand)
#   jointnet-pingpong      the DDS floor: a JointState ping answered by a JointCommand pong
add_library(jointnet_analysis STATIC
  src/analysis/trace.cpp
  src/analysis/metrics.cpp
  src/analysis/latency.cpp
  src/analysis/stability.cpp
  src/analysis/format.cpp
)
add_library(jointnet::analysis ALIAS jointnet_analysis)
target_include_directories(jointnet_analysis PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                    $<INSTALL_INTERFACE:include>)
target_link_libraries(jointnet_analysis PUBLIC jointnet::base Eigen3::Eigen nlohmann_json::nlohmann_json
                                        PRIVATE jointnet_warnings)

add_library(jointnet_closed_loop STATIC src/closed_loop/closed_loop.cpp)
add_library(jointnet::closed_loop ALIAS jointnet_closed_loop)
target_link_libraries(jointnet_closed_loop PUBLIC jointnet::analysis jointnet::plant jointnet::agents
                                           PRIVATE jointnet_warnings)

add_library(jointnet_launcher STATIC
  src/launcher/process.cpp
  src/launcher/node_commands.cpp
  src/launcher/conductor.cpp
  src/launcher/launcher.cpp
  src/launcher/domain.cpp
  src/launcher/plot.cpp
  src/launcher/progress.cpp
)
add_library(jointnet::launcher ALIAS jointnet_launcher)
target_link_libraries(jointnet_launcher PUBLIC jointnet::analysis jointnet::agents jointnet::node
                                               nlohmann_json::nlohmann_json
                                        PRIVATE jointnet_warnings)

add_library(jointnet_experiments STATIC
  src/experiments/experiment.cpp
  src/experiments/report.cpp
  src/experiments/report_html.cpp
  src/experiments/run.cpp
  src/experiments/swap.cpp
  src/experiments/latency_bench.cpp
  src/experiments/delay_sweep.cpp
  src/experiments/live_swap.cpp
  src/experiments/design_study.cpp
  src/experiments/model_report.cpp
  src/experiments/open_loop.cpp
  src/experiments/soak.cpp
)
add_library(jointnet::experiments ALIAS jointnet_experiments)
target_link_libraries(jointnet_experiments PUBLIC jointnet::launcher jointnet::designer
                                           PRIVATE jointnet::swap jointnet::plant Eigen3::Eigen yaml-cpp
                                                   jointnet_warnings)

# jointnet::placement: placement files (deploy/placements/) and the netns and containers back ends.
add_library(jointnet_placement STATIC
  src/placement/placement.cpp
  src/placement/placement_profile.cpp
  src/placement/netns.cpp
  src/placement/containers.cpp
  src/placement/deployment_run.cpp
)
add_library(jointnet::placement ALIAS jointnet_placement)
target_link_libraries(jointnet_placement PUBLIC jointnet::launcher jointnet::dds
                                         PRIVATE yaml-cpp jointnet_warnings)

add_library(jointnet_deploy INTERFACE)
add_library(jointnet::deploy ALIAS jointnet_deploy)
target_link_libraries(jointnet_deploy INTERFACE jointnet::experiments jointnet::launcher
                                          jointnet::placement)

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
  cli/top_command.cpp
  cli/top_model.cpp
  cli/deploy_command.cpp
  cli/security_command.cpp
  cli/bench_soak_command.cpp
)
target_include_directories(jointnet PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(jointnet PRIVATE jointnet::experiments jointnet::launcher jointnet::placement jointnet::designer jointnet::design_options jointnet::plant jointnet::plant_core jointnet::node
                                       CLI11::CLI11 nlohmann_json::nlohmann_json jointnet_warnings)

add_executable(jointnet-pingpong tools/pingpong_main.cpp)
target_link_libraries(jointnet-pingpong PRIVATE jointnet::node jointnet::analysis jointnet_warnings)

install(TARGETS jointnet_analysis jointnet_closed_loop jointnet_launcher jointnet_experiments
                jointnet_placement
                jointnet_deploy EXPORT jointnetTargets
        ARCHIVE DESTINATION lib)
install(TARGETS jointnet jointnet-pingpong RUNTIME DESTINATION bin)
install(DIRECTORY include/ DESTINATION include)
install(DIRECTORY qos/ DESTINATION share/jointnet/qos)
install(DIRECTORY plot/ DESTINATION share/jointnet/plot FILES_MATCHING PATTERN "*.py")
