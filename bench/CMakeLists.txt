# Each component declares its benchmarks in bench/<component>.cmake.
include(${CMAKE_CURRENT_SOURCE_DIR}/plant.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/designer.cmake OPTIONAL)
if(JOINTNET_BUILD_RUNTIME)
  include(${CMAKE_CURRENT_SOURCE_DIR}/runtime.cmake OPTIONAL)
endif()
