# designer/: the design library, the delay margin and the swap protocol core.
set(_d ${CMAKE_CURRENT_LIST_DIR})
foreach(t arm math lmi io delay h2)
  jointnet_unit_test(NAME designer_${t}_test SOURCES ${_d}/designer_${t}_test.cpp
                     LIBS jointnet::designer)
endforeach()
jointnet_unit_test(NAME designer_swap_test SOURCES ${_d}/designer_swap_test.cpp LIBS jointnet::swap)
jointnet_unit_test(NAME swap_tick_estimate_test SOURCES ${_d}/swap_tick_estimate_test.cpp
                   LIBS jointnet::swap)
jointnet_unit_test(NAME designer_cli_test SOURCES ${_d}/designer_cli_test.cpp
                   LIBS jointnet::designer nlohmann_json::nlohmann_json LABELS integration)
add_dependencies(designer_cli_test jointnet jointnet-agent jointnet-plant jointnet-designer)
# DesignerCli.LinkIntegratorReachesOneMilliradianInLockstep: DDS domains 52, 54, 55;
# DesignerCli.RunDesignsWithTheOptionsOfDesign: domain 53.
jointnet_unit_test(NAME swap_coordinator_test SOURCES ${_d}/swap_coordinator_test.cpp
                   LIBS jointnet::swap)
# The designer node as a real process (DDS domain 231; design now with design options: 57).
jointnet_unit_test(NAME designer_node_test SOURCES ${_d}/designer_node_test.cpp
                   LIBS jointnet::base nlohmann_json::nlohmann_json LABELS integration)
add_dependencies(designer_node_test jointnet-designer)
target_include_directories(designer_node_test PRIVATE ${JOINTNET_TEST_SUPPORT})
target_compile_definitions(designer_node_test PRIVATE
                           JOINTNET_DESIGNER_EXE="$<TARGET_FILE:jointnet-designer>")
