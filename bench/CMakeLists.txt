# Each component declares its benchmarks in bench/<component>.cmake.
include(${CMAKE_CURRENT_SOURCE_DIR}/plant.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/designer.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/runtime.cmake OPTIONAL)
