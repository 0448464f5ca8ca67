cmake_minimum_required(VERSION 3.25)
project(dtof VERSION 0.1.0 DESCRIPTION "Doppler time-of-flight imaging" LANGUAGES CXX)

# Top-level build or a subproject (add_subdirectory): tests and tools only by default at top level.
string(COMPARE EQUAL "${CMAKE_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}" DTOF_IS_TOP)

option(DTOF_BUILD_IO "Build dtof::io: npy, capture and result folders, PNG (nlohmann-json, stb, zlib)" ON)
option(DTOF_BUILD_TESTS "Build the test suite" ${DTOF_IS_TOP})
option(DTOF_BUILD_EXAMPLES "Build the examples" ${DTOF_IS_TOP})
option(DTOF_BUILD_APPS "Build the dtof command-line tool (needs DTOF_BUILD_IO, CLI11)" ${DTOF_IS_TOP})
option(DTOF_BUILD_DRIVERS "Build the hardware driver library (libusb)" ${DTOF_IS_TOP})
option(DTOF_BUILD_BENCH "Build the Google Benchmark programs" OFF)
option(DTOF_BUILD_FUZZERS "Build the libFuzzer targets (tests/fuzz; needs Clang)" OFF)
option(DTOF_INSTALL "Generate the install rules" ${DTOF_IS_TOP})

# dtof_require(<found> <what> <Debian package> <option>): a part that was asked
# for and cannot be built stops the configuration, saying what is missing and
# the two ways out; nothing asked for disappears silently.
function(dtof_require found what package option)
  if(NOT ${found})
    message(FATAL_ERROR "dtof: ${option} is ON but ${what} was not found. Install the Debian "
                        "package ${package} (scripts/install-deps installs every dependency), "
                        "or configure with -D${option}=OFF.")
  endif()
endfunction()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(xsimd 8 REQUIRED)
# Debian's xsimd 8.1 package names "xtl" as a link dependency without finding it;
# xsimd only needs xtl for its optional xtl::xcomplex support, so stand in an empty target.
if(NOT TARGET xtl)
  add_library(xtl INTERFACE IMPORTED)
endif()

# The core: header-only, needs Eigen and xsimd only.
add_library(dtof INTERFACE)
add_library(dtof::dtof ALIAS dtof)
target_compile_features(dtof INTERFACE cxx_std_20)
target_include_directories(dtof INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The pipeline (dtof/pipeline) shares rows out to threads.
find_package(Threads REQUIRED)
target_link_libraries(dtof INTERFACE Eigen3::Eigen xsimd Threads::Threads)

# I/O (npy, capture folders, PNG): header-only, adds nlohmann-json, stb and zlib.
set(DTOF_HAVE_IO OFF)
if(DTOF_BUILD_IO)
  find_package(nlohmann_json 3.10 QUIET)
  dtof_require(nlohmann_json_FOUND "nlohmann-json 3.10 (nlohmann_jsonConfig.cmake)" nlohmann-json3-dev DTOF_BUILD_IO)
  find_path(DTOF_STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb)
  dtof_require(DTOF_STB_INCLUDE_DIR "stb (stb_image_write.h)" libstb-dev DTOF_BUILD_IO)
  find_package(ZLIB QUIET)
  dtof_require(ZLIB_FOUND "zlib (the PNG files' deflate)" zlib1g-dev DTOF_BUILD_IO)
  add_library(dtof_io INTERFACE)
  add_library(dtof::io ALIAS dtof_io)
  set_target_properties(dtof_io PROPERTIES EXPORT_NAME io)
  target_link_libraries(dtof_io INTERFACE dtof nlohmann_json::nlohmann_json ZLIB::ZLIB)
  target_include_directories(dtof_io SYSTEM INTERFACE $<BUILD_INTERFACE:${DTOF_STB_INCLUDE_DIR}>)
  set(DTOF_HAVE_IO ON)
endif()
if(DTOF_BUILD_APPS AND NOT DTOF_BUILD_IO)
  message(FATAL_ERROR "dtof: DTOF_BUILD_APPS needs DTOF_BUILD_IO (the tool reads and writes "
                      "capture folders); configure with -DDTOF_BUILD_APPS=OFF or -DDTOF_BUILD_IO=ON.")
endif()

if(DTOF_IS_TOP)
  set(CMAKE_CXX_EXTENSIONS OFF)
endif()

if(DTOF_BUILD_TESTS)
  enable_testing()
endif()

# The instruction sets of the kernels (include/dtof/kernels/isas.def) and dtof_add_isa_sources.
set(DTOF_ISA_LIST_FILE ${PROJECT_SOURCE_DIR}/include/dtof/kernels/isas.def)
include(${PROJECT_SOURCE_DIR}/cmake/dtofIsas.cmake)

add_subdirectory(src/kernels)
if(DTOF_BUILD_DRIVERS)
  add_subdirectory(drivers)
endif()
if(DTOF_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(DTOF_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(DTOF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(DTOF_BUILD_TESTS)
  add_subdirectory(tests)
endif()

if(DTOF_INSTALL)
  install(DIRECTORY include/dtof DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set(_targets dtof)
  if(DTOF_HAVE_IO)
    list(APPEND _targets dtof_io)
  endif()
  install(TARGETS ${_targets} EXPORT dtofTargets)
  install(EXPORT dtofTargets NAMESPACE dtof:: DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/dtof)
  configure_package_config_file(cmake/dtofConfig.cmake.in
    ${PROJECT_BINARY_DIR}/dtofConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/dtof
    PATH_VARS CMAKE_INSTALL_INCLUDEDIR)
  # Header-only core: the version file must not pin the consumer's pointer size.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/dtofConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/dtofConfig.cmake ${PROJECT_BINARY_DIR}/dtofConfigVersion.cmake
    cmake/dtofIsas.cmake DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/dtof)
endif()
