# libFuzzer targets for every parser of untrusted input (docs/security.md),
# built with -DDTOF_BUILD_FUZZERS=ON (the "fuzz" preset: Clang 14, ASan and
# UBSan on every library). Each target is a ctest test that fuzzes for
# DTOF_FUZZ_SECONDS from its seed corpus (corpus/<target>) and fails on a
# crash, a sanitizer report, a slow input or an allocation above the limit.
# New inputs go to the build folder (corpus-work/<target>), crashes to
# artifacts/. A compiler without libFuzzer skips all of this with a message.
if(NOT DTOF_BUILD_FUZZERS)
  return()
endif()

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
check_cxx_source_compiles([[
#include <cstddef>
#include <cstdint>
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
]] DTOF_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
add_custom_target(dtof_fuzzers)
if(NOT DTOF_HAVE_LIBFUZZER)
  message(STATUS "dtof: ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} cannot link "
                 "-fsanitize=fuzzer (libFuzzer); the fuzz targets are skipped (use the \"fuzz\" "
                 "preset: clang++-14 and libclang-rt-14-dev)")
  return()
endif()

set(DTOF_FUZZ_SECONDS 15 CACHE STRING "Seconds each fuzz target runs as a ctest test")
set(DTOF_FUZZ_MAX_LEN 262144 CACHE STRING "Largest fuzz input [bytes]")

set(_io_targets npy meta_json capture_folder result_folder calibration_folder)
set(_driver_targets usbtmc_device usbtmc_header scpi_responses)
set(_targets)
if(DTOF_HAVE_IO)
  list(APPEND _targets ${_io_targets})
endif()
if(TARGET dtof::drivers)
  list(APPEND _targets ${_driver_targets})
endif()

foreach(t IN LISTS _targets)
  set(exe dtof_fuzz_${t})
  add_executable(${exe} fuzz_${t}.cpp)
  target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  if(t IN_LIST _io_targets)
    target_link_libraries(${exe} PRIVATE dtof::io)
  else()
    target_link_libraries(${exe} PRIVATE dtof::drivers)
  endif()
  add_dependencies(dtof_fuzzers ${exe})

  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus-work/${t})
  file(MAKE_DIRECTORY ${work} ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
  set(dict)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dict/${t}.dict)
    set(dict -dict=${CMAKE_CURRENT_SOURCE_DIR}/dict/${t}.dict)
  endif()
  add_test(NAME fuzz_${t}
    COMMAND ${exe} -max_total_time=${DTOF_FUZZ_SECONDS} -max_len=${DTOF_FUZZ_MAX_LEN}
            -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=256 -print_final_stats=1
            -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/artifacts/${t}- ${dict}
            ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  math(EXPR _timeout "${DTOF_FUZZ_SECONDS} + 120")
  set_tests_properties(fuzz_${t} PROPERTIES LABELS fuzz TIMEOUT ${_timeout})
endforeach()
