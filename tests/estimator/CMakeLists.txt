# Estimator tests: pure filter maths, planners, and estimator-in-the-loop runs with fixed seeds.
ipt_gtest(test_estimator_filter SOURCES test_filter.cpp LIBS ipt_estimator TIMEOUT 60)
ipt_gtest(test_estimator_resampling SOURCES test_resampling.cpp LIBS ipt_estimator TIMEOUT 60)
