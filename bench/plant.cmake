# Open-loop plant benchmark (issue 2, section 6).
add_executable(plant_bench plant_bench.cpp)
target_link_libraries(plant_bench PRIVATE jointnet::plant benchmark::benchmark jointnet_warnings)
target_compile_definitions(plant_bench PRIVATE JOINTNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
