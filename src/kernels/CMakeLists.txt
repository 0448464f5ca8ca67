# dtof::kernels_dispatch: the pixel kernels for every instruction set of
# include/dtof/kernels/isas.def this compiler can target, picked at run time
# from the CPU. isa_unit.cpp is compiled once per instruction set with its own
# flags (dtof_add_isa_sources, cmake/dtofIsas.cmake); dispatch.cpp (the checks
# and the choice) is compiled with none.
add_library(dtof_kernels_dispatch STATIC dispatch.cpp)
add_library(dtof::kernels_dispatch ALIAS dtof_kernels_dispatch)
set_target_properties(dtof_kernels_dispatch PROPERTIES EXPORT_NAME kernels_dispatch POSITION_INDEPENDENT_CODE ON)
target_link_libraries(dtof_kernels_dispatch PUBLIC dtof)
# Code that includes dtof/pipeline runs the dispatched kernels when it links this library.
target_compile_definitions(dtof_kernels_dispatch INTERFACE DTOF_HAVE_KERNELS_DISPATCH=1)
dtof_add_isa_sources(dtof_kernels_dispatch isa_unit.cpp)

dtof_isa_units(_dtof_compiled)
message(STATUS "dtof: kernel instruction sets: ${_dtof_compiled}")
set(DTOF_KERNEL_ISAS "${_dtof_compiled}" CACHE INTERNAL "instruction sets of dtof::kernels_dispatch")

if(DTOF_INSTALL)
  install(TARGETS dtof_kernels_dispatch EXPORT dtofTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
