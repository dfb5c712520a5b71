# Designer benchmark (issue 3, section 5): LMI-LQR solve time on CSDP vs the number of joints.
add_executable(designer_bench designer_bench.cpp)
target_link_libraries(designer_bench PRIVATE jointnet::designer jointnet::plant benchmark::benchmark
                                             jointnet_warnings)
target_compile_definitions(designer_bench PRIVATE JOINTNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
