# The dtof tool as a user runs it: exit statuses, one-line errors, the JSON
# of `dtof design`, and the demo path (simulate the fan, reconstruct it).
if(NOT TARGET dtof_tool)
  return()
endif()

dtof_add_test(dtof_test_cli SOURCES test_cli.cpp LIBS dtof::io LABELS cli)
target_compile_definitions(dtof_test_cli PRIVATE DTOF_TOOL="$<TARGET_FILE:dtof_tool>"
                                                 DTOF_TEST_WORK="${CMAKE_CURRENT_BINARY_DIR}/work")
add_dependencies(dtof_test_cli dtof_tool)

# --align and --denoise of `dtof reconstruct`, against the truth.
dtof_add_test(dtof_test_cli_align SOURCES test_cli_align.cpp LIBS dtof::io LABELS cli)
target_compile_definitions(dtof_test_cli_align PRIVATE DTOF_TOOL="$<TARGET_FILE:dtof_tool>"
                                                       DTOF_TEST_WORK="${CMAKE_CURRENT_BINARY_DIR}/work_align")
add_dependencies(dtof_test_cli_align dtof_tool)

# A rig's hidden physics, sweeps of `dtof simulate` and `dtof capture`.
dtof_add_test(dtof_test_cli_rig SOURCES test_cli_rig.cpp LIBS dtof::io LABELS cli)
target_compile_definitions(dtof_test_cli_rig PRIVATE DTOF_TOOL="$<TARGET_FILE:dtof_tool>"
                                                     DTOF_TEST_WORK="${CMAKE_CURRENT_BINARY_DIR}/work_rig")
add_dependencies(dtof_test_cli_rig dtof_tool)

# dtof calibrate, dtof info on a calibration folder, reconstruct --calibration.
dtof_add_test(dtof_test_cli_calibration SOURCES test_cli_calibration.cpp LIBS dtof::io LABELS cli)
target_compile_definitions(dtof_test_cli_calibration PRIVATE DTOF_TOOL="$<TARGET_FILE:dtof_tool>"
                                                             DTOF_TEST_WORK="${CMAKE_CURRENT_BINARY_DIR}/work_calibration")
add_dependencies(dtof_test_cli_calibration dtof_tool)

# Sequences: simulate --frames, reconstruct of a sequence folder, capture --frames.
dtof_add_test(dtof_test_cli_sequence SOURCES test_cli_sequence.cpp LIBS dtof::io LABELS cli)
target_compile_definitions(dtof_test_cli_sequence PRIVATE DTOF_TOOL="$<TARGET_FILE:dtof_tool>"
                                                          DTOF_TEST_WORK="${CMAKE_CURRENT_BINARY_DIR}/work_sequence")
add_dependencies(dtof_test_cli_sequence dtof_tool)

# The demo path, small: what scripts/demo runs, at the pmd19k size, checked
# by a CMake script (exit statuses, files, the error table).
add_test(NAME dtof_cli_demo_path
         COMMAND ${CMAKE_COMMAND} -DDTOF_TOOL=$<TARGET_FILE:dtof_tool>
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/demo_path
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/demo_path.cmake)
set_tests_properties(dtof_cli_demo_path PROPERTIES LABELS cli TIMEOUT 300)

# dtof compare-layouts: validation, the table, the folder's files, atomic writing.
dtof_add_test(dtof_test_cli_compare SOURCES test_cli_compare.cpp LIBS dtof::io LABELS cli)
target_compile_definitions(dtof_test_cli_compare PRIVATE DTOF_TOOL="$<TARGET_FILE:dtof_tool>"
                                                         DTOF_TEST_WORK="${CMAKE_CURRENT_BINARY_DIR}/work_compare")
add_dependencies(dtof_test_cli_compare dtof_tool)

# The tool with a layout registered by the program (examples/mosaic_tool.cpp).
if(TARGET dtof_mosaic_tool)
  dtof_add_test(dtof_test_cli_mosaic SOURCES test_cli_mosaic.cpp LIBS dtof::io LABELS cli)
  target_compile_definitions(dtof_test_cli_mosaic PRIVATE
    DTOF_TOOL="$<TARGET_FILE:dtof_mosaic_tool>" DTOF_PLAIN_TOOL="$<TARGET_FILE:dtof_tool>"
    DTOF_TEST_WORK="${CMAKE_CURRENT_BINARY_DIR}/work_mosaic")
  add_dependencies(dtof_test_cli_mosaic dtof_mosaic_tool dtof_tool)
endif()
