# dtof::kernels_dispatch: the pixel kernels for every instruction set this
# compiler can target, picked at run time from the CPU. One translation unit
# per instruction set, each compiled with its own flags; dispatch.cpp (the
# checks and the choice) is compiled with none.
include(CheckCXXCompilerFlag)

add_library(dtof_kernels_dispatch STATIC dispatch.cpp)
add_library(dtof::kernels_dispatch ALIAS dtof_kernels_dispatch)
set_target_properties(dtof_kernels_dispatch PROPERTIES EXPORT_NAME kernels_dispatch POSITION_INDEPENDENT_CODE ON)
target_link_libraries(dtof_kernels_dispatch PUBLIC dtof)
# Code that includes dtof/pipeline runs the dispatched kernels when it links this library.
target_compile_definitions(dtof_kernels_dispatch INTERFACE DTOF_HAVE_KERNELS_DISPATCH=1)

set(_dtof_x86 OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64|i[3-6]86|x86)$")
  set(_dtof_x86 ON)
endif()

# name | flags
set(_dtof_isas
  "sse2|-msse2"
  "sse4_2|-msse4.2"
  "avx2|-mavx2 -mfma"
  "avx512bw|-mavx512f -mavx512cd -mavx512dq -mavx512bw")

set(_dtof_compiled "")
if(_dtof_x86)
  foreach(entry IN LISTS _dtof_isas)
    string(REPLACE "|" ";" parts "${entry}")
    list(GET parts 0 name)
    list(GET parts 1 flags_str)
    separate_arguments(flags UNIX_COMMAND "${flags_str}")
    string(MAKE_C_IDENTIFIER "DTOF_KERNELS_FLAGS_${name}" var)
    check_cxx_compiler_flag("${flags_str}" ${var})
    if(${var})
      set_source_files_properties(isa_${name}.cpp PROPERTIES COMPILE_OPTIONS "${flags}")
      target_sources(dtof_kernels_dispatch PRIVATE isa_${name}.cpp)
      string(TOUPPER ${name} upper)
      target_compile_definitions(dtof_kernels_dispatch PRIVATE DTOF_KERNELS_HAVE_${upper}=1)
      list(APPEND _dtof_compiled ${name})
      set(DTOF_KERNEL_FLAGS_${name} "${flags}" CACHE INTERNAL "compile flags of the ${name} kernels")
    endif()
  endforeach()
else()
  target_sources(dtof_kernels_dispatch PRIVATE isa_native.cpp)
  target_compile_definitions(dtof_kernels_dispatch PRIVATE DTOF_KERNELS_HAVE_NATIVE=1)
  list(APPEND _dtof_compiled native)
  set(DTOF_KERNEL_FLAGS_native "" CACHE INTERNAL "")
endif()
message(STATUS "dtof: kernel instruction sets: ${_dtof_compiled}")
set(DTOF_KERNEL_ISAS "${_dtof_compiled}" CACHE INTERNAL "instruction sets of dtof::kernels_dispatch")

# dtof_add_isa_sources(<target> <file prefix> <macro prefix>): adds <file prefix><isa>.cpp for
# every instruction set the library holds, compiled with that set's flags, and defines
# <macro prefix><ISA>=1 on the target. Tests and benchmarks use it for their own
# per-instruction-set translation units.
function(dtof_add_isa_sources target prefix macro)
  foreach(name IN LISTS DTOF_KERNEL_ISAS)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${prefix}${name}.cpp)
      set_source_files_properties(${prefix}${name}.cpp PROPERTIES COMPILE_OPTIONS "${DTOF_KERNEL_FLAGS_${name}}")
      target_sources(${target} PRIVATE ${prefix}${name}.cpp)
      string(TOUPPER ${name} upper)
      target_compile_definitions(${target} PRIVATE ${macro}${upper}=1)
    endif()
  endforeach()
endfunction()

if(DTOF_INSTALL)
  install(TARGETS dtof_kernels_dispatch EXPORT dtofTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
