# jointnet::designer: augmentation (eq. 6), decentralized LMI-LQR on CSDP (eqs. 14, 19-21),
# centralized LMI, DARE LQR, closed-loop analysis, gains files.
find_path(JOINTNET_CSDP_INCLUDE_DIR csdp/declarations.h PATHS /usr/include REQUIRED)
find_library(JOINTNET_CSDP_LIBRARY NAMES sdp PATHS /usr/lib/x86_64-linux-gnu REQUIRED)
find_package(LAPACK REQUIRED)
find_package(BLAS REQUIRED)

add_library(jointnet_designer
  src/weights.cpp
  src/augmented_model.cpp
  src/riccati.cpp
  src/csdp_runner.cpp
  src/lmi_design.cpp
  src/analysis.cpp
  src/delay.cpp
  src/gains_file.cpp
  src/design.cpp
  src/swap_checks.cpp
)
add_library(jointnet::designer ALIAS jointnet_designer)
target_include_directories(jointnet_designer PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                    $<INSTALL_INTERFACE:include>)
target_include_directories(jointnet_designer SYSTEM PRIVATE ${JOINTNET_CSDP_INCLUDE_DIR})
target_link_libraries(jointnet_designer
  PUBLIC jointnet::plant Eigen3::Eigen
  PRIVATE yaml-cpp ${JOINTNET_CSDP_LIBRARY} ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES} m
          jointnet_warnings)
install(TARGETS jointnet_designer ARCHIVE DESTINATION lib LIBRARY DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)
