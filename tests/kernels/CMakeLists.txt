dtof_add_test(dtof_test_kernels SOURCES test_accuracy.cpp test_invalid.cpp test_lists.cpp fixed_tables.cpp run.cpp
              LIBS dtof::dtof dtof::kernels_dispatch)
# the same kernels with the test plan folded in, one translation unit per instruction set
dtof_add_isa_sources(dtof_test_kernels fixed_unit.cpp)
# the CMake side of the instruction-set list, for test_lists.cpp
dtof_isa_all(_dtof_all_isas)
dtof_isa_units(_dtof_units)
string(REPLACE ";" "," _dtof_all_isas "${_dtof_all_isas}")
string(REPLACE ";" "," _dtof_units "${_dtof_units}")
target_compile_definitions(dtof_test_kernels PRIVATE "DTOF_TEST_CMAKE_ALL_ISAS=\"${_dtof_all_isas}\""
                                                     "DTOF_TEST_CMAKE_UNITS=\"${_dtof_units}\"")

# A kernel defined outside the library, dispatched through the public extension points only.
dtof_add_test(dtof_test_kernels_toy SOURCES toy/test_toy.cpp LIBS dtof::dtof dtof::kernels_dispatch)
dtof_add_isa_sources(dtof_test_kernels_toy toy/toy_unit.cpp)
