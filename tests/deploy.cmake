# Tests of jointnet::deploy (launcher-side metrics).
jointnet_unit_test(NAME deploy_metrics_test SOURCES unit/deploy_metrics_test.cpp LIBS jointnet::deploy)
jointnet_unit_test(NAME deploy_experiment_test SOURCES unit/deploy_experiment_test.cpp
                   LIBS jointnet::deploy)
jointnet_unit_test(NAME deploy_report_test SOURCES unit/deploy_report_test.cpp
                   LIBS jointnet::deploy jointnet::designer)
jointnet_unit_test(NAME deploy_run_test SOURCES integration/deploy_run_test.cpp
                   LIBS jointnet::deploy LABELS integration RUN_SERIAL)
add_dependencies(deploy_run_test jointnet jointnet-agent jointnet-plant jointnet-designer)
