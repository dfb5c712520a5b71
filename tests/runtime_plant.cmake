# Tests of the runtime component (runtime/): the in-process closed loop, the trace CSV, and
# jointnet-plant + jointnet-agent processes over real DDS in lockstep. Paths relative to tests/.
set(_rp ${CMAKE_CURRENT_LIST_DIR})

jointnet_unit_test(NAME runtime_closed_loop_test SOURCES ${_rp}/unit/runtime_closed_loop_test.cpp
                   LIBS jointnet::runtime jointnet::designer)
target_include_directories(runtime_closed_loop_test PRIVATE ${_rp}/integration)

jointnet_unit_test(NAME runtime_plant_integration_test
                   SOURCES ${_rp}/integration/runtime_plant_integration_test.cpp
                   LIBS jointnet::runtime jointnet::designer jointnet::dds jointnet::deploy nlohmann_json::nlohmann_json
                   LABELS integration)
target_include_directories(runtime_plant_integration_test PRIVATE ${_rp}/integration)
add_dependencies(runtime_plant_integration_test jointnet-plant jointnet-agent jointnet-designer)
target_compile_definitions(runtime_plant_integration_test PRIVATE
  JOINTNET_PLANT_EXE="$<TARGET_FILE:jointnet-plant>"
  JOINTNET_AGENT_EXE="$<TARGET_FILE:jointnet-agent>"
  JOINTNET_DESIGNER_EXE="$<TARGET_FILE:jointnet-designer>")
