# Tests of the latency/jitter measurement (issue 6, part A): the analysis and real-time hygiene
# (unit), and `jointnet bench latency` end to end (integration; DDS domains 212-214).
jointnet_unit_test(NAME deploy_latency_test SOURCES unit/deploy_latency_test.cpp
                   LIBS jointnet::deploy jointnet::dds)
jointnet_unit_test(NAME bench_latency_test SOURCES integration/bench_latency_test.cpp
                   LIBS jointnet::dds nlohmann_json::nlohmann_json LABELS integration RUN_SERIAL)
add_dependencies(bench_latency_test jointnet jointnet-agent jointnet-plant jointnet-designer
                 jointnet-pingpong)
