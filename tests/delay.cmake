# Tests of issue 6, part B (delay/jitter/loss injection and the delay margin). Paths relative to
# tests/. DDS domain ids 220-229.
jointnet_unit_test(NAME dds_impairment_test SOURCES unit/dds_impairment_test.cpp LIBS jointnet::dds)
jointnet_unit_test(NAME designer_delay_test SOURCES unit/designer_delay_test.cpp LIBS jointnet::designer)
# A short sweep (0 and 20 ms) over real processes in realtime mode, and the --impair input errors.
jointnet_unit_test(NAME bench_delay_test SOURCES integration/bench_delay_test.cpp
                   LIBS jointnet::dds nlohmann_json::nlohmann_json LABELS integration RUN_SERIAL)
add_dependencies(bench_delay_test jointnet jointnet-agent jointnet-plant jointnet-designer)
