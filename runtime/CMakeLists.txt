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

# jointnet-plant: one DDS participant simulating the arm (lockstep or realtime).
add_executable(jointnet-plant
  src/plant_main.cpp
  src/plant_node.cpp
)
target_include_directories(jointnet-plant PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(jointnet-plant PRIVATE jointnet::runtime jointnet::plant jointnet::dds
                                             CLI11::CLI11 nlohmann_json::nlohmann_json
                                             jointnet_warnings)
target_compile_definitions(jointnet-plant PRIVATE
  JOINTNET_DEFAULT_ROBOT="${PROJECT_SOURCE_DIR}/models/compact_arm.yaml")
install(TARGETS jointnet_runtime jointnet-plant ARCHIVE DESTINATION lib RUNTIME DESTINATION bin)
install(DIRECTORY include/ DESTINATION include)

# jointnet-designer: publishes the joints' gains (file or fresh design), then stays up.
add_executable(jointnet-designer
  src/designer_main.cpp
  src/designer_node.cpp
)
target_include_directories(jointnet-designer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(jointnet-designer PRIVATE jointnet::designer jointnet::plant jointnet::dds
                                                CLI11::CLI11 jointnet_warnings)
target_compile_definitions(jointnet-designer PRIVATE
  JOINTNET_DEFAULT_ROBOT="${PROJECT_SOURCE_DIR}/models/compact_arm.yaml")
install(TARGETS jointnet-designer RUNTIME DESTINATION bin)
