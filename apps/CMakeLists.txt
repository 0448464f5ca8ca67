# The dtof command-line tool: argument parsing, reading, one call of the
# library's pipeline (dtof/pipeline), writing and printing.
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
target_link_libraries(dtof_tool PRIVATE dtof::io CLI11::CLI11)
if(TARGET dtof::kernels_dispatch)
  target_link_libraries(dtof_tool PRIVATE dtof::kernels_dispatch)
endif()
target_compile_definitions(dtof_tool PRIVATE DTOF_VERSION="${PROJECT_VERSION}")

# Hardware subcommands (dtof devices, dtof capture) when the driver library is built.
if(TARGET dtof::drivers AND EXISTS ${PROJECT_SOURCE_DIR}/drivers/include/dtof/drivers/cli.hpp)
  target_link_libraries(dtof_tool PRIVATE dtof::drivers)
  target_compile_definitions(dtof_tool PRIVATE DTOF_TOOL_HAVE_DRIVERS=1)
endif()

if(DTOF_INSTALL)
  install(TARGETS dtof_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
