# dtof::drivers: the compiled hardware library (libusb-1.0, found with pkg-config).
# It depends on the core (dtof::dtof) and libusb only: no dtof::io, no simulator.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBUSB QUIET IMPORTED_TARGET libusb-1.0)
endif()
if(NOT PKG_CONFIG_FOUND OR NOT LIBUSB_FOUND)
  if(NOT PKG_CONFIG_FOUND)
    set(_dtof_missing "pkg-config (Debian package pkg-config), which finds libusb-1.0,")
  else()
    set(_dtof_missing "libusb-1.0 (Debian package libusb-1.0-0-dev)")
  endif()
  message(FATAL_ERROR
    "dtof: DTOF_BUILD_DRIVERS is ON but ${_dtof_missing} was not found.\n"
    "The driver library (dtof::drivers) and the `dtof devices` / `dtof capture` commands need it.\n"
    "Install it (apt-get install libusb-1.0-0-dev pkg-config), or configure with "
    "-DDTOF_BUILD_DRIVERS=OFF to build without the driver library.")
endif()

set(DTOF_DRIVERS_SOURCES
  src/usb_error_text.cpp
  src/usb_context.cpp
  src/usb_device.cpp
  src/usb_transport.cpp
  src/usbtmc_header.cpp
  src/usbtmc_quirks.cpp
  src/usbtmc_device.cpp
  src/scpi_dialect.cpp
  src/signal_generator.cpp
  src/emulated_generator.cpp
  src/device_role.cpp
  src/usb_camera.cpp
  src/replay_camera.cpp
  src/capture_sequencer.cpp
)
# The generator dialects (dialect_registry.hpp): one file each, and the registry.
file(GLOB DTOF_DRIVERS_DIALECTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/dialects/*.cpp)
list(APPEND DTOF_DRIVERS_SOURCES ${DTOF_DRIVERS_DIALECTS})

# The sources are compiled once, position-independent, and linked into the
# library (static or shared as BUILD_SHARED_LIBS says) and, for the tests,
# into an always-shared twin that proves the shared build links.
add_library(dtof_drivers_objects OBJECT ${DTOF_DRIVERS_SOURCES})
set_target_properties(dtof_drivers_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)

function(dtof_drivers_usage target scope)
  target_compile_features(${target} ${scope} cxx_std_20)
  target_include_directories(${target} ${scope}
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
endfunction()

dtof_drivers_usage(dtof_drivers_objects PUBLIC)
target_include_directories(dtof_drivers_objects PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(dtof_drivers_objects PUBLIC dtof::dtof PRIVATE PkgConfig::LIBUSB)

add_library(dtof_drivers $<TARGET_OBJECTS:dtof_drivers_objects>)
add_library(dtof::drivers ALIAS dtof_drivers)
set_target_properties(dtof_drivers PROPERTIES EXPORT_NAME drivers VERSION ${PROJECT_VERSION}
                                              SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
dtof_drivers_usage(dtof_drivers PUBLIC)
target_link_libraries(dtof_drivers PUBLIC dtof::dtof PRIVATE PkgConfig::LIBUSB)

if(DTOF_BUILD_TESTS)
  add_library(dtof_drivers_shared SHARED $<TARGET_OBJECTS:dtof_drivers_objects>)
  dtof_drivers_usage(dtof_drivers_shared PUBLIC)
  target_link_libraries(dtof_drivers_shared PUBLIC dtof::dtof PRIVATE PkgConfig::LIBUSB)
endif()

# dtof::sim_camera: the simulated camera and its connection to the simulator.
add_subdirectory(sim)

if(DTOF_INSTALL)
  install(TARGETS dtof_drivers dtof_sim_camera EXPORT dtofDriversTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/dtof/drivers sim/include/dtof/drivers DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dtof)
  install(EXPORT dtofDriversTargets NAMESPACE dtof:: DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/dtof
          FILE dtofDriversTargets.cmake)
endif()
