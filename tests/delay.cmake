# Tests of issue 6, part B (delay/jitter/loss injection and the delay margin). Paths relative to
# tests/. DDS domain ids 220-229.
jointnet_unit_test(NAME dds_impairment_test SOURCES unit/dds_impairment_test.cpp LIBS jointnet::dds)
jointnet_unit_test(NAME designer_delay_test SOURCES unit/designer_delay_test.cpp LIBS jointnet::designer)
