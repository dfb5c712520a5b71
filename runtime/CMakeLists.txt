# jointnet::runtime: the closed loop without DDS (plant stepper + the agents' JointController) and
# the per-tick trace; jointnet-plant: the plant as a DDS participant.
add_library(jointnet_runtime STATIC
  src/closed_loop.cpp
  src/plant_stepper.cpp
  src/trace.cpp
)
add_library(jointnet::runtime ALIAS jointnet_runtime)
target_include_directories(jointnet_runtime PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                   $<INSTALL_INTERFACE:include>)
target_link_libraries(jointnet_runtime PUBLIC jointnet::plant jointnet::agents
                                       PRIVATE jointnet_warnings)

# jointnet::runtime_nodes: the DDS shells (plant node, designer node) as functions, so that the
# stand-alone executables below and the `jointnet` CLI can run the same code.
add_library(jointnet_runtime_nodes STATIC
  src/plant_node.cpp
  src/designer_node.cpp
)
add_library(jointnet::runtime_nodes ALIAS jointnet_runtime_nodes)
target_link_libraries(jointnet_runtime_nodes
  PUBLIC jointnet::runtime jointnet::dds
  PRIVATE jointnet::designer nlohmann_json::nlohmann_json jointnet_warnings)

# jointnet-plant: one DDS participant simulating the arm (lockstep or realtime).
add_executable(jointnet-plant src/plant_main.cpp)
target_link_libraries(jointnet-plant PRIVATE jointnet::runtime_nodes CLI11::CLI11 jointnet_warnings)
target_compile_definitions(jointnet-plant PRIVATE
  JOINTNET_DEFAULT_ROBOT="${PROJECT_SOURCE_DIR}/models/compact_arm.yaml")

# jointnet-designer: publishes the joints' gains (file or fresh design), then stays up.
add_executable(jointnet-designer src/designer_main.cpp)
target_link_libraries(jointnet-designer PRIVATE jointnet::runtime_nodes CLI11::CLI11
                                                jointnet_warnings)
target_compile_definitions(jointnet-designer PRIVATE
  JOINTNET_DEFAULT_ROBOT="${PROJECT_SOURCE_DIR}/models/compact_arm.yaml")
install(TARGETS jointnet_runtime jointnet_runtime_nodes jointnet-plant jointnet-designer
        ARCHIVE DESTINATION lib RUNTIME DESTINATION bin)
install(DIRECTORY include/ DESTINATION include)
