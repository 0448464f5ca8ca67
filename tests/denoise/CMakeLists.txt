dtof_add_test(dtof_test_denoise SOURCES test_denoise.cpp LIBS dtof::dtof)
dtof_add_test(dtof_test_denoise_threads SOURCES test_threads.cpp LIBS dtof::dtof)
# The pooled denoiser against the simulator's truth and an oracle of the true surfaces.
dtof_add_test(dtof_test_denoise_pooled SOURCES test_pooled.cpp LIBS dtof::dtof)
dtof_add_test(dtof_test_denoise_pooled_core SOURCES test_pooled_core.cpp LIBS dtof::dtof)
