# Tests of live gain swaps (issue 5): the designer's swap checks (unit) and the stage / commit /
# abort protocol with real processes over real DDS (integration). Paths relative to tests/.
set(_sw ${CMAKE_CURRENT_LIST_DIR})

jointnet_unit_test(NAME designer_swap_test SOURCES ${_sw}/unit/designer_swap_test.cpp
                   LIBS jointnet::designer)
jointnet_unit_test(NAME runtime_tick_estimate_test SOURCES ${_sw}/unit/runtime_tick_estimate_test.cpp
                   LIBS jointnet::runtime)

# Real processes over real DDS (domains 200-209): lockstep `jointnet run --swap-at` twice
# (bumpless and not) and one realtime session (refusals, abort, retry, restart).
jointnet_unit_test(NAME swap_integration_test SOURCES ${_sw}/integration/swap_integration_test.cpp
                   LIBS jointnet::deploy jointnet::designer jointnet::runtime jointnet::dds
                        nlohmann_json::nlohmann_json
                   LABELS integration RUN_SERIAL)
add_dependencies(swap_integration_test jointnet jointnet-plant jointnet-agent jointnet-designer)
target_compile_definitions(swap_integration_test PRIVATE
  JOINTNET_EXE="$<TARGET_FILE:jointnet>"
  JOINTNET_PLANT_EXE="$<TARGET_FILE:jointnet-plant>"
  JOINTNET_AGENT_EXE="$<TARGET_FILE:jointnet-agent>"
  JOINTNET_DESIGNER_EXE="$<TARGET_FILE:jointnet-designer>")
