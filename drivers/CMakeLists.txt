# dtof::drivers: the compiled hardware library (libusb-1.0, found with pkg-config).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)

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
  src/usb_camera.cpp
  src/replay_camera.cpp
  src/simulated_camera.cpp
  src/capture_sequencer.cpp
  src/cli.cpp
)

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
target_link_libraries(dtof_drivers_objects PUBLIC dtof::dtof PRIVATE PkgConfig::LIBUSB)
if(DTOF_HAVE_IO)
  target_link_libraries(dtof_drivers_objects PRIVATE dtof::io)
  target_compile_definitions(dtof_drivers_objects PRIVATE DTOF_DRIVERS_HAVE_IO=1)
endif()

add_library(dtof_drivers $<TARGET_OBJECTS:dtof_drivers_objects>)
add_library(dtof::drivers ALIAS dtof_drivers)
set_target_properties(dtof_drivers PROPERTIES EXPORT_NAME drivers VERSION ${PROJECT_VERSION}
                                              SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
dtof_drivers_usage(dtof_drivers PUBLIC)
target_link_libraries(dtof_drivers PUBLIC dtof::dtof PRIVATE PkgConfig::LIBUSB)
if(DTOF_HAVE_IO)
  target_link_libraries(dtof_drivers PRIVATE dtof::io)
endif()

if(DTOF_BUILD_TESTS)
  add_library(dtof_drivers_shared SHARED $<TARGET_OBJECTS:dtof_drivers_objects>)
  dtof_drivers_usage(dtof_drivers_shared PUBLIC)
  target_link_libraries(dtof_drivers_shared PUBLIC dtof::dtof PRIVATE PkgConfig::LIBUSB)
  if(DTOF_HAVE_IO)
    target_link_libraries(dtof_drivers_shared PRIVATE dtof::io)
  endif()
endif()

if(DTOF_INSTALL)
  install(TARGETS dtof_drivers EXPORT dtofDriversTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/dtof/drivers DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dtof)
  install(EXPORT dtofDriversTargets NAMESPACE dtof:: DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/dtof
          FILE dtofDriversTargets.cmake)
endif()
