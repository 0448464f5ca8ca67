# The dtof command-line tool: argument parsing, reading, one call of the
# library's pipeline (dtof/pipeline), writing and printing.

# dtof devices and dtof capture (hardware.hpp), without the argument parsing:
# a library of their own, so the tests run them in process.
if(TARGET dtof::drivers AND TARGET dtof::sim_camera)
  add_library(dtof_tool_hardware STATIC src/cmd_devices.cpp src/cmd_capture.cpp)
  target_include_directories(dtof_tool_hardware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(dtof_tool_hardware PUBLIC dtof::drivers dtof::sim_camera dtof::io)
endif()

find_package(CLI11 2.1 CONFIG QUIET)
if(NOT CLI11_FOUND)
  message(FATAL_ERROR
    "dtof: DTOF_BUILD_APPS is ON but CLI11 2.1 or later was not found; the dtof tool needs it.\n"
    "Install it (Debian package libcli11-dev), or configure with -DDTOF_BUILD_APPS=OFF "
    "to build without the tool.")
endif()

# The whole tool as a library (dtof::tool::run in commands.hpp), so that a
# program that registers its own layouts is the tool knowing them
# (examples/mosaic_tool.cpp).
add_library(dtof_tool_cli STATIC
  src/main.cpp
  src/cmd_design.cpp
  src/cmd_simulate.cpp
  src/cmd_reconstruct.cpp
  src/cmd_calibrate.cpp
  src/cmd_info.cpp
  src/cmd_compare.cpp)
target_include_directories(dtof_tool_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(dtof_tool_cli PUBLIC dtof::io PRIVATE CLI11::CLI11)
if(TARGET dtof::kernels_dispatch)
  target_link_libraries(dtof_tool_cli PUBLIC dtof::kernels_dispatch)
endif()
target_compile_definitions(dtof_tool_cli PRIVATE DTOF_VERSION="${PROJECT_VERSION}")
# `calibrate` reconstructs its sweep and `compare-layouts` reconstructs every
# layout's capture, so these commands compile the whole pipeline; in one
# translation unit it is compiled once.
set_target_properties(dtof_tool_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
set_source_files_properties(src/cmd_reconstruct.cpp src/cmd_calibrate.cpp src/cmd_compare.cpp
                            PROPERTIES UNITY_GROUP pipeline)

# Hardware subcommands (dtof devices, dtof capture) when the driver library is built.
if(TARGET dtof_tool_hardware)
  target_link_libraries(dtof_tool_cli PUBLIC dtof_tool_hardware)
  target_compile_definitions(dtof_tool_cli PRIVATE DTOF_TOOL_HAVE_DRIVERS=1)
endif()

# The executable is called dtof; its target has another name because the
# header-only library target is already `dtof` (dtof::dtof).
add_executable(dtof_tool src/dtof_main.cpp)
set_target_properties(dtof_tool PROPERTIES OUTPUT_NAME dtof)
target_link_libraries(dtof_tool PRIVATE dtof_tool_cli)

if(DTOF_INSTALL)
  install(TARGETS dtof_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
