# jointnet::plant: robot description, dynamics, linearization, CVODE simulation, sensor models.
add_library(jointnet_plant
  src/robot_model.cpp
  src/dynamics.cpp
  src/linearization.cpp
  src/synthetic_chain.cpp
  src/simulator.cpp
  src/sensors.cpp
  src/csv_io.cpp
)
add_library(jointnet::plant ALIAS jointnet_plant)
target_include_directories(jointnet_plant PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                 $<INSTALL_INTERFACE:include>)
target_link_libraries(jointnet_plant
  PUBLIC Eigen3::Eigen ${orocos_kdl_LIBRARIES}
  PRIVATE yaml-cpp ${urdfdom_LIBRARIES} tinyxml SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunnonlinsolfixedpoint_shared jointnet_warnings)
target_include_directories(jointnet_plant SYSTEM PUBLIC ${orocos_kdl_INCLUDE_DIRS}
                                          PRIVATE ${urdfdom_INCLUDE_DIRS})
install(TARGETS jointnet_plant ARCHIVE DESTINATION lib LIBRARY DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)
