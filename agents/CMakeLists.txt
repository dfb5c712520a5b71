# jointnet::agents: the joint controller law (pure, allocation-free; no DDS).
add_library(jointnet_agents STATIC
  src/joint_controller.cpp
  src/reference.cpp
)
add_library(jointnet::agents ALIAS jointnet_agents)
target_include_directories(jointnet_agents PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                  $<INSTALL_INTERFACE:include>)
target_link_libraries(jointnet_agents PRIVATE jointnet_warnings)

# jointnet-agent: one DDS participant controlling one joint. Links ONLY the controller core, the
# DDS helpers/types, Fast DDS and CLI11: never plant, model or designer code (a test checks it).
add_executable(jointnet-agent
  src/agent_main.cpp
  src/agent_node.cpp
)
target_include_directories(jointnet-agent PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(jointnet-agent PRIVATE jointnet::agents jointnet::dds CLI11::CLI11
                                             jointnet_warnings)
install(TARGETS jointnet-agent RUNTIME DESTINATION bin)
install(DIRECTORY include/ DESTINATION include)
