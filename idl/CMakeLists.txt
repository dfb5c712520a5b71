# DDS types generated at build time into the build folder, as the library jointnet::idl.
jointnet_idl_library(TARGET jointnet_idl FILES jointnet.idl)
add_library(jointnet::idl ALIAS jointnet_idl)

# Thin DDS helpers: participant from the XML profile, typed readers/writers, conversions to the
# value types of jointnet/dds/samples.hpp. Public headers in include/jointnet/dds/.
add_library(jointnet_dds STATIC
  src/convert.cpp
  src/impairment.cpp
  src/participant.cpp
  src/realtime.cpp
  src/samples.cpp
  src/shm_cleanup.cpp
  src/shutdown.cpp
)
add_library(jointnet::dds ALIAS jointnet_dds)
target_include_directories(jointnet_dds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:include>)
find_package(Threads REQUIRED)
target_link_libraries(jointnet_dds PUBLIC jointnet::idl fastrtps fastcdr Threads::Threads
                                   PRIVATE jointnet_warnings)
get_filename_component(JOINTNET_QOS_SOURCE_FILE
                       ${CMAKE_CURRENT_SOURCE_DIR}/../deploy/qos/jointnet_qos.xml ABSOLUTE)
target_compile_definitions(jointnet_dds PRIVATE
  JOINTNET_QOS_SOURCE_FILE="${JOINTNET_QOS_SOURCE_FILE}"
  JOINTNET_QOS_INSTALL_FILE="${CMAKE_INSTALL_PREFIX}/share/jointnet/qos/jointnet_qos.xml")

# The DDS floor: a ping-pong with the JointState/JointCommand types and profiles.
add_executable(jointnet-pingpong tools/pingpong_main.cpp)
target_link_libraries(jointnet-pingpong PRIVATE jointnet::dds CLI11::CLI11 jointnet_warnings)
install(TARGETS jointnet-pingpong RUNTIME DESTINATION bin)
