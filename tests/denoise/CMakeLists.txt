dtof_add_test(dtof_test_denoise SOURCES test_denoise.cpp LIBS dtof::dtof)
