# idl/: the DDS helpers and profiles, the impairment shim, the node chassis.
set(_d ${CMAKE_CURRENT_LIST_DIR})
jointnet_unit_test(NAME dds_test SOURCES ${_d}/dds_test.cpp LIBS jointnet::dds)
jointnet_unit_test(NAME dds_impairment_test SOURCES ${_d}/dds_impairment_test.cpp LIBS jointnet::dds)
jointnet_unit_test(NAME node_test SOURCES ${_d}/node_test.cpp LIBS jointnet::node)
jointnet_unit_test(NAME security_test SOURCES ${_d}/security_test.cpp LIBS jointnet::dds)
# DDS domains 60-61: the dead shared-memory port guard (issue 12).
jointnet_unit_test(NAME shm_guard_test SOURCES ${_d}/shm_guard_test.cpp LIBS jointnet::dds)
# DDS domain 91: the teardown watchdog (Fast DDS 2.9's teardown deadlock).
jointnet_unit_test(NAME teardown_test SOURCES ${_d}/teardown_test.cpp LIBS jointnet::dds)
