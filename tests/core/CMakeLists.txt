dtof_add_test(dtof_test_core SOURCES test_correlation.cpp test_plan.cpp test_signal.cpp test_static.cpp LIBS dtof::dtof)
dtof_add_test(dtof_test_quantity SOURCES test_quantity.cpp LIBS dtof::dtof)
