# The dtof command-line tool. The reconstruction pipeline is a small static
# library of its own so that the tests can drive it without the executable.
find_package(Threads REQUIRED)

add_library(dtof_tool_core STATIC src/reconstruction.cpp)
target_include_directories(dtof_tool_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(dtof_tool_core PUBLIC dtof::io Threads::Threads)
target_compile_definitions(dtof_tool_core PRIVATE DTOF_VERSION="${PROJECT_VERSION}")
# The closed-form estimators run in the SIMD kernels (run-time dispatch) when
# the library is built; otherwise in a scalar loop with the same results.
if(TARGET dtof::kernels_dispatch)
  target_link_libraries(dtof_tool_core PRIVATE dtof::kernels_dispatch)
  target_compile_definitions(dtof_tool_core PRIVATE DTOF_TOOL_HAVE_KERNELS=1)
endif()

find_package(CLI11 2.1 CONFIG QUIET)
if(NOT CLI11_FOUND)
  message(STATUS "dtof: CLI11 not found (libcli11-dev); the dtof tool is not built")
  return()
endif()

# The executable is called dtof; its target has another name because the
# header-only library target is already `dtof` (dtof::dtof).
add_executable(dtof_tool
  src/main.cpp
  src/cmd_design.cpp
  src/cmd_simulate.cpp
  src/cmd_reconstruct.cpp
  src/cmd_info.cpp)
set_target_properties(dtof_tool PROPERTIES OUTPUT_NAME dtof)
target_link_libraries(dtof_tool PRIVATE dtof_tool_core CLI11::CLI11)
target_compile_definitions(dtof_tool PRIVATE DTOF_VERSION="${PROJECT_VERSION}")

# Hardware subcommands (dtof devices, dtof capture) when the driver library is built.
if(TARGET dtof::drivers AND EXISTS ${PROJECT_SOURCE_DIR}/drivers/include/dtof/drivers/cli.hpp)
  target_link_libraries(dtof_tool PRIVATE dtof::drivers)
  target_compile_definitions(dtof_tool PRIVATE DTOF_TOOL_HAVE_DRIVERS=1)
endif()

if(DTOF_INSTALL)
  install(TARGETS dtof_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
