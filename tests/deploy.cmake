# Tests of jointnet::deploy (launcher-side metrics).
jointnet_unit_test(NAME deploy_metrics_test SOURCES unit/deploy_metrics_test.cpp LIBS jointnet::deploy)
jointnet_unit_test(NAME deploy_experiment_test SOURCES unit/deploy_experiment_test.cpp
                   LIBS jointnet::deploy)
jointnet_unit_test(NAME deploy_report_test SOURCES unit/deploy_report_test.cpp
                   LIBS jointnet::deploy jointnet::designer)
