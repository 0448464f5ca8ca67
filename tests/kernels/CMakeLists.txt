dtof_add_test(dtof_test_kernels SOURCES test_accuracy.cpp test_invalid.cpp fixed_tables.cpp run.cpp
              LIBS dtof::dtof dtof::kernels_dispatch)
# the same kernels with the test plan folded in, one translation unit per instruction set
dtof_add_isa_sources(dtof_test_kernels fixed_ DTOF_TEST_HAVE_)
