# Tests of the runtime (issue 4): the controller core, the DDS helpers and profiles, and the
# jointnet-agent process over real DDS. Paths are relative to this file.
set(_rt ${CMAKE_CURRENT_LIST_DIR})

jointnet_unit_test(NAME controller_test SOURCES ${_rt}/unit/controller_test.cpp
                   LIBS jointnet::agents)

jointnet_unit_test(NAME dds_test SOURCES ${_rt}/unit/dds_test.cpp LIBS jointnet::dds)

# The agent over real DDS on loopback (separate jointnet-agent processes, own domain ids).
# The link interface of jointnet-agent and the libraries under it, for the link-dependency test.
set(_link_file ${CMAKE_BINARY_DIR}/runtime_tests/jointnet-agent.link.txt)
file(GENERATE OUTPUT ${_link_file} CONTENT
"jointnet-agent: $<TARGET_PROPERTY:jointnet-agent,LINK_LIBRARIES>
jointnet_agents: $<TARGET_PROPERTY:jointnet_agents,LINK_LIBRARIES>;$<TARGET_PROPERTY:jointnet_agents,INTERFACE_LINK_LIBRARIES>
jointnet_dds: $<TARGET_PROPERTY:jointnet_dds,LINK_LIBRARIES>;$<TARGET_PROPERTY:jointnet_dds,INTERFACE_LINK_LIBRARIES>
jointnet_idl: $<TARGET_PROPERTY:jointnet_idl,LINK_LIBRARIES>;$<TARGET_PROPERTY:jointnet_idl,INTERFACE_LINK_LIBRARIES>
")
jointnet_unit_test(NAME agent_integration_test SOURCES ${_rt}/integration/agent_integration_test.cpp
                   LIBS jointnet::dds jointnet::agents jointnet::deploy LABELS integration)
add_dependencies(agent_integration_test jointnet-agent jointnet-pingpong)
target_compile_definitions(agent_integration_test PRIVATE
  JOINTNET_AGENT_EXE="$<TARGET_FILE:jointnet-agent>"
  JOINTNET_PINGPONG_EXE="$<TARGET_FILE:jointnet-pingpong>"
  JOINTNET_AGENT_LINK_FILE="${_link_file}")
