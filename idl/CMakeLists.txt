# idl/: the bottom layer. Nothing here depends on another jointnet component.
#   jointnet::base  the one error type and exit codes, and where the installed data lives
#   jointnet::idl   the DDS types, generated from jointnet.idl by fastddsgen at build time
#   jointnet::dds   participant from the XML profile, typed readers/writers, value types,
#                   DDS-Security files (OpenSSL libcrypto)
#   jointnet::node  the node chassis: shared node options and their parser, the logger,
#                   real-time settings, clean shutdown
add_library(jointnet_base STATIC src/base/paths.cpp src/base/text.cpp)
add_library(jointnet::base ALIAS jointnet_base)
target_include_directories(jointnet_base PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                $<INSTALL_INTERFACE:include>)
target_link_libraries(jointnet_base PRIVATE jointnet_warnings)

jointnet_idl_library(TARGET jointnet_idl FILES jointnet.idl)
add_library(jointnet::idl ALIAS jointnet_idl)

add_library(jointnet_dds STATIC
  src/dds/convert.cpp
  src/dds/event_thread.cpp
  src/dds/impairment.cpp
  src/dds/participant.cpp
  src/dds/samples.cpp
  src/dds/security.cpp
  src/dds/teardown.cpp
  src/dds/security_init.cpp
  src/dds/shm_cleanup.cpp
)
add_library(jointnet::dds ALIAS jointnet_dds)
target_include_directories(jointnet_dds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:include>)
find_package(Threads REQUIRED)
target_link_libraries(jointnet_dds PUBLIC jointnet::base jointnet::idl fastrtps fastcdr Threads::Threads
                                   PRIVATE OpenSSL::Crypto jointnet_warnings)

add_library(jointnet_node STATIC
  src/node/log.cpp
  src/node/options.cpp
  src/node/realtime.cpp
  src/node/shutdown.cpp
)
add_library(jointnet::node ALIAS jointnet_node)
target_link_libraries(jointnet_node PUBLIC jointnet::dds CLI11::CLI11 PRIVATE jointnet_warnings)

install(TARGETS jointnet_base jointnet_idl jointnet_dds jointnet_node EXPORT jointnetTargets
        ARCHIVE DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)
install(FILES jointnet.idl DESTINATION share/jointnet/idl)
