dtof_add_test(dtof_test_core SOURCES test_correlation.cpp LIBS dtof::dtof)
