# Real processes over real DDS on loopback (label "integration"). DDS domains: agent 171-179,
# plant/lockstep 180-194, swap 200-209, bench latency 212-214, bench delay 220-229; safety 20-24;
# security 30-33, jointnet run --watchdog-ms/--safe-law 34; bad data on the wire (fuzz) 35-36; a frozen plant 37; deployments on network namespaces (deploy_netns_test) 40-49; designer restart 62, a frozen designer 65, a sender killed mid-write (shm_kill_test) 66;
# jointnet run --integrator 199, --processes 229 and 230 (issue 14; 80-84 are the benchmarks');
# deployments in containers 85-87.
set(_d ${CMAKE_CURRENT_LIST_DIR})
set(_nodes jointnet jointnet-agent jointnet-plant jointnet-designer jointnet-pingpong)

# The link interface of jointnet-agent and the libraries under it, for the link-dependency test.
set(_link_file ${CMAKE_BINARY_DIR}/tests/jointnet-agent.link.txt)
file(GENERATE OUTPUT ${_link_file} CONTENT
"jointnet-agent: $<TARGET_PROPERTY:jointnet-agent,LINK_LIBRARIES>
jointnet_agents: $<TARGET_PROPERTY:jointnet_agents,LINK_LIBRARIES>;$<TARGET_PROPERTY:jointnet_agents,INTERFACE_LINK_LIBRARIES>
jointnet_agent_intake: $<TARGET_PROPERTY:jointnet_agent_intake,LINK_LIBRARIES>;$<TARGET_PROPERTY:jointnet_agent_intake,INTERFACE_LINK_LIBRARIES>
jointnet_node: $<TARGET_PROPERTY:jointnet_node,LINK_LIBRARIES>;$<TARGET_PROPERTY:jointnet_node,INTERFACE_LINK_LIBRARIES>
jointnet_dds: $<TARGET_PROPERTY:jointnet_dds,LINK_LIBRARIES>;$<TARGET_PROPERTY:jointnet_dds,INTERFACE_LINK_LIBRARIES>
jointnet_idl: $<TARGET_PROPERTY:jointnet_idl,LINK_LIBRARIES>;$<TARGET_PROPERTY:jointnet_idl,INTERFACE_LINK_LIBRARIES>
jointnet_base: $<TARGET_PROPERTY:jointnet_base,LINK_LIBRARIES>;$<TARGET_PROPERTY:jointnet_base,INTERFACE_LINK_LIBRARIES>
")

# jointnet_integration_test(NAME n SOURCES ... LIBS ... [SERIAL])
function(jointnet_integration_test)
  cmake_parse_arguments(ARG "SERIAL" "NAME" "SOURCES;LIBS" ${ARGN})
  if(ARG_SERIAL)
    jointnet_unit_test(NAME ${ARG_NAME} SOURCES ${ARG_SOURCES} LIBS ${ARG_LIBS} LABELS integration
                       RUN_SERIAL)
  else()
    jointnet_unit_test(NAME ${ARG_NAME} SOURCES ${ARG_SOURCES} LIBS ${ARG_LIBS} LABELS integration)
  endif()
  add_dependencies(${ARG_NAME} ${_nodes})
  target_include_directories(${ARG_NAME} PRIVATE ${JOINTNET_TEST_SUPPORT})
  target_compile_definitions(${ARG_NAME} PRIVATE
    JOINTNET_EXE="$<TARGET_FILE:jointnet>"
    JOINTNET_PLANT_EXE="$<TARGET_FILE:jointnet-plant>"
    JOINTNET_AGENT_EXE="$<TARGET_FILE:jointnet-agent>"
    JOINTNET_DESIGNER_EXE="$<TARGET_FILE:jointnet-designer>"
    JOINTNET_PINGPONG_EXE="$<TARGET_FILE:jointnet-pingpong>"
    JOINTNET_AGENT_LINK_FILE="${_link_file}")
endfunction()

jointnet_integration_test(NAME agent_integration_test SOURCES ${_d}/agent_integration_test.cpp
                          LIBS jointnet::dds jointnet::agents jointnet::deploy)
jointnet_integration_test(NAME runtime_plant_integration_test
                          SOURCES ${_d}/runtime_plant_integration_test.cpp
                          LIBS jointnet::closed_loop jointnet::designer jointnet::deploy)
jointnet_integration_test(NAME deploy_run_test SOURCES ${_d}/deploy_run_test.cpp
                          LIBS jointnet::deploy SERIAL)
jointnet_integration_test(NAME swap_integration_test SOURCES ${_d}/swap_integration_test.cpp
                          LIBS jointnet::deploy jointnet::swap SERIAL)
jointnet_integration_test(NAME designer_restart_test SOURCES ${_d}/designer_restart_test.cpp
                          LIBS jointnet::deploy jointnet::swap SERIAL)
jointnet_integration_test(NAME bench_latency_test SOURCES ${_d}/bench_latency_test.cpp
                          LIBS jointnet::dds nlohmann_json::nlohmann_json SERIAL)
jointnet_integration_test(NAME bench_delay_test SOURCES ${_d}/bench_delay_test.cpp
                          LIBS jointnet::dds nlohmann_json::nlohmann_json SERIAL)
# Issue 12: drive watchdog, kill -9 / restart of an agent, plant sessions (domains 20-22), a
# frozen plant (37).
jointnet_integration_test(NAME safety_integration_test SOURCES ${_d}/safety_integration_test.cpp
                          LIBS jointnet::designer jointnet::deploy SERIAL)
# Issue 12: jointnet run --kill-agent / --restart-agent / --on-fault (domains 23-24),
# --watchdog-ms / --safe-law (34).
jointnet_integration_test(NAME safety_run_test SOURCES ${_d}/safety_run_test.cpp
                          LIBS jointnet::deploy nlohmann_json::nlohmann_json SERIAL)
# report.html of a lockstep run, rendered by chromium when installed: DDS domain 75.
find_package(ZLIB REQUIRED)
jointnet_integration_test(NAME report_html_test SOURCES ${_d}/report_html_test.cpp
                          LIBS jointnet::base ZLIB::ZLIB nlohmann_json::nlohmann_json SERIAL)
# `jointnet top` in a pseudo-terminal (tmux) on a realtime run: DDS domain 74.
jointnet_integration_test(NAME top_integration_test SOURCES ${_d}/top_integration_test.cpp
                          LIBS jointnet::deploy SERIAL)
# Deployments on network namespaces (root; skipped otherwise). DDS domains 40-49.
jointnet_integration_test(NAME deploy_netns_test SOURCES ${_d}/deploy_netns_test.cpp
                          LIBS jointnet::deploy jointnet::closed_loop jointnet::designer SERIAL)
# DDS-Security (domains 30-34): the no-certificate, observer, bad-permissions and secure-run tests.
jointnet_integration_test(NAME security_integration_test
                          SOURCES ${_d}/security_integration_test.cpp
                          LIBS jointnet::dds jointnet::analysis SERIAL)
# Deployments in containers (root, podman; skipped otherwise). DDS domains 85-87.
jointnet_integration_test(NAME deploy_containers_test SOURCES ${_d}/deploy_containers_test.cpp
                          LIBS jointnet::deploy jointnet::closed_loop jointnet::designer SERIAL)
# Bad data on the wire (issue 12, domain 35): hostile samples on every topic of a realtime run;
# a flood of swap requests without a reply reader (domain 36).
jointnet_integration_test(NAME fuzz_integration_test SOURCES ${_d}/fuzz_integration_test.cpp
                          LIBS jointnet::dds jointnet::analysis jointnet::launcher SERIAL)
# Issue 12 / session 8: a sender SIGKILLed inside Fast DDS's shared-memory send path must not stop
# the other senders' samples (DDS domain 63). shm_kill_writer is its helper process.
add_executable(shm_kill_writer ${_d}/shm_kill_writer_main.cpp)
target_link_libraries(shm_kill_writer PRIVATE jointnet::node jointnet_warnings)
jointnet_integration_test(NAME shm_kill_test SOURCES ${_d}/shm_kill_test.cpp
                          LIBS jointnet::deploy SERIAL)
add_dependencies(shm_kill_test shm_kill_writer)
