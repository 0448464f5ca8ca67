# dtof::drivers tests. No test touches real hardware; every wait is bounded
# (emulated instruments answer at once, timeouts are milliseconds).
if(NOT TARGET dtof::drivers)
  return() # configured with DTOF_BUILD_DRIVERS=OFF
endif()
set(_sources test_usbtmc_header.cpp test_usbtmc_device.cpp test_published_traces.cpp test_adversarial.cpp
             test_hostile_input.cpp
             test_scpi_dialect.cpp test_dialect_registry.cpp test_generator.cpp
             test_usb.cpp test_device_role.cpp test_cameras.cpp)
set(_libs dtof::drivers dtof::sim_camera)
if(DTOF_HAVE_IO)
  # The sequencer's capture, written as a folder by the caller (capture_folder.hpp, dtof::io),
  # with the built-in layouts and with one the test registers (examples/mosaic2x2.hpp).
  list(APPEND _sources test_sequencer.cpp test_sequencer_layouts.cpp)
  list(APPEND _libs dtof::io)
endif()
dtof_add_test(dtof_test_drivers SOURCES ${_sources} LIBS ${_libs} LABELS drivers)
set_tests_properties(dtof_test_drivers PROPERTIES TIMEOUT 120)

# `dtof devices` and `dtof capture` in process (apps/src/hardware.hpp).
if(TARGET dtof_tool_hardware)
  dtof_add_test(dtof_test_drivers_capture SOURCES test_capture_cli.cpp LIBS dtof_tool_hardware
                LABELS drivers)
  set_tests_properties(dtof_test_drivers_capture PROPERTIES TIMEOUT 120)
endif()

# The same library built shared: it links, loads and works.
if(TARGET dtof_drivers_shared)
  dtof_add_test(dtof_test_drivers_shared SOURCES test_shared_library.cpp LIBS dtof_drivers_shared
                LABELS drivers)
  set_tests_properties(dtof_test_drivers_shared PROPERTIES TIMEOUT 60)
endif()
