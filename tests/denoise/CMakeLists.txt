dtof_add_test(dtof_test_denoise SOURCES test_denoise.cpp LIBS dtof::dtof)
dtof_add_test(dtof_test_denoise_threads SOURCES test_threads.cpp LIBS dtof::dtof)
