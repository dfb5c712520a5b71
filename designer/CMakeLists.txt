# designer/: the gains.
#   jointnet::designer  augmentation (eq. 6), decentralized LMI-LQR on CSDP (eqs. 14, 19-21),
#                       centralized LMI, DARE LQR, closed-loop analysis, delay margin, gains files
#   jointnet::swap      the live gain swap protocol without transport (src/swap): the checks of a
#                       new set, the coordinator's state machine, the loop-tick estimate; the
#                       DDS client of the protocol is header-only (swap/client.hpp)
#   jointnet-designer   the designer as one DDS participant (node/): publishes the gains and
#                       coordinates swaps
find_path(JOINTNET_CSDP_INCLUDE_DIR csdp/declarations.h PATHS /usr/include REQUIRED)
find_library(JOINTNET_CSDP_LIBRARY NAMES sdp PATHS /usr/lib/x86_64-linux-gnu REQUIRED)
find_package(LAPACK REQUIRED)
find_package(BLAS REQUIRED)

add_library(jointnet_designer STATIC
  src/weights.cpp
  src/augmented_model.cpp
  src/riccati.cpp
  src/csdp_runner.cpp
  src/lmi_design.cpp
  src/analysis.cpp
  src/delay.cpp
  src/structured_h2.cpp
  src/gains_file.cpp
  src/design.cpp
  src/gain_source.cpp
)
add_library(jointnet::designer ALIAS jointnet_designer)
target_include_directories(jointnet_designer PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                    $<INSTALL_INTERFACE:include>)
target_include_directories(jointnet_designer SYSTEM PRIVATE ${JOINTNET_CSDP_INCLUDE_DIR})
target_link_libraries(jointnet_designer
  PUBLIC jointnet::plant Eigen3::Eigen
  PRIVATE yaml-cpp ${JOINTNET_CSDP_LIBRARY} ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES} m
          jointnet_warnings)

add_library(jointnet_swap STATIC src/swap/checks.cpp src/swap/coordinator.cpp)
add_library(jointnet::swap ALIAS jointnet_swap)
target_link_libraries(jointnet_swap PUBLIC jointnet::designer jointnet::dds PRIVATE jointnet_warnings)

# The design options of every command that designs (CLI11): `jointnet design|run|swap|bench` and
# jointnet-designer's design now take the same names, help and checks. Linked by executables
# only (not exported).
add_library(jointnet_design_options STATIC cli/design_options.cpp)
add_library(jointnet::design_options ALIAS jointnet_design_options)
target_include_directories(jointnet_design_options PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(jointnet_design_options PUBLIC jointnet::designer CLI11::CLI11
                                              PRIVATE jointnet_warnings)

add_executable(jointnet-designer node/designer_main.cpp node/designer_node.cpp)
target_include_directories(jointnet-designer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/node)
target_link_libraries(jointnet-designer PRIVATE jointnet::swap jointnet::node
                                                jointnet::design_options jointnet_warnings)

install(TARGETS jointnet_designer jointnet_swap EXPORT jointnetTargets ARCHIVE DESTINATION lib)
install(TARGETS jointnet-designer RUNTIME DESTINATION bin)
install(DIRECTORY include/ DESTINATION include)
