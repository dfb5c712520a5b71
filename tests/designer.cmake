# Tests of jointnet::designer (issue 3).
jointnet_unit_test(NAME designer_arm_test SOURCES unit/designer_arm_test.cpp
                   LIBS jointnet::designer)
jointnet_unit_test(NAME designer_math_test SOURCES unit/designer_math_test.cpp
                   LIBS jointnet::designer)
jointnet_unit_test(NAME designer_lmi_test SOURCES unit/designer_lmi_test.cpp
                   LIBS jointnet::designer)
jointnet_unit_test(NAME designer_io_test SOURCES unit/designer_io_test.cpp
                   LIBS jointnet::designer)
jointnet_unit_test(NAME designer_cli_test SOURCES unit/designer_cli_test.cpp
                   LIBS jointnet::designer nlohmann_json::nlohmann_json LABELS integration)
add_dependencies(designer_cli_test jointnet)
