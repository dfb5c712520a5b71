# Tests of jointnet::plant (issue 2).
add_library(jointnet_plant_test_support STATIC unit/plant_test_support.cpp)
target_link_libraries(jointnet_plant_test_support PUBLIC jointnet::plant yaml-cpp GTest::gtest)
target_compile_definitions(jointnet_plant_test_support PUBLIC
  JOINTNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

jointnet_unit_test(NAME plant_robot_model_test SOURCES unit/plant_robot_model_test.cpp
                   LIBS jointnet_plant_test_support)
jointnet_unit_test(NAME plant_dynamics_test SOURCES unit/plant_dynamics_test.cpp
                   LIBS jointnet_plant_test_support)
jointnet_unit_test(NAME plant_linearization_test SOURCES unit/plant_linearization_test.cpp
                   LIBS jointnet_plant_test_support)
jointnet_unit_test(NAME plant_simulator_test SOURCES unit/plant_simulator_test.cpp
                   LIBS jointnet_plant_test_support)
jointnet_unit_test(NAME plant_sensors_test SOURCES unit/plant_sensors_test.cpp
                   LIBS jointnet_plant_test_support)
jointnet_unit_test(NAME plant_csv_test SOURCES unit/plant_csv_test.cpp
                   LIBS jointnet_plant_test_support)
jointnet_unit_test(NAME plant_cli_test SOURCES unit/plant_cli_test.cpp
                   LIBS jointnet_plant_test_support LABELS "unit;cli")
add_dependencies(plant_cli_test jointnet)
jointnet_unit_test(NAME plant_alloc_test SOURCES unit/plant_alloc_test.cpp
                   LIBS jointnet_plant_test_support)
