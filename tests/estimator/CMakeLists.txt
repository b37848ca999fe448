# Estimator tests: pure filter maths, planners and the session API (against an analytic stand-in
# model), and estimator-in-the-loop runs against the plant simulator with fixed seeds.
ipt_gtest(test_estimator_filter SOURCES test_filter.cpp LIBS ipt_estimator TIMEOUT 60 LABELS unit)
ipt_gtest(test_estimator_resampling SOURCES test_resampling.cpp LIBS ipt_estimator TIMEOUT 60 LABELS unit)
ipt_gtest(test_estimator_planner SOURCES test_planner.cpp LIBS ipt_estimator TIMEOUT 60 LABELS unit)
if(TARGET ipt_estimator_bench)
  ipt_gtest(test_estimator_loop SOURCES test_loop.cpp LIBS ipt_estimator_bench TIMEOUT 120 LABELS loop)
endif()
