dtof_add_test(dtof_test_core SOURCES test_correlation.cpp test_plan.cpp test_signal.cpp test_static.cpp LIBS dtof::dtof)
dtof_add_test(dtof_test_quantity SOURCES test_quantity.cpp LIBS dtof::dtof)

# The umbrella header alone, with the core target only (see test_umbrella.cpp).
dtof_add_test(dtof_test_umbrella SOURCES test_umbrella.cpp LIBS dtof::dtof)

# Bundle headers: the real tree passes, a tree missing an include fails.
add_test(NAME dtof_bundle_headers
  COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include/dtof -P ${CMAKE_CURRENT_SOURCE_DIR}/check_bundles.cmake)
add_test(NAME dtof_bundle_headers_broken
  COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/data/bundles_broken -P ${CMAKE_CURRENT_SOURCE_DIR}/check_bundles.cmake)
set_tests_properties(dtof_bundle_headers_broken PROPERTIES
  PASS_REGULAR_EXPRESSION "x/x.hpp does not include b.hpp")

# A part that was asked for but cannot be built stops the configuration with a
# message naming the missing package; the same configuration without that
# part configures.
add_test(NAME configure.missing_json_fails
  COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR} -B ${CMAKE_CURRENT_BINARY_DIR}/configure_missing_json
          -G ${CMAKE_GENERATOR} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
          -DCMAKE_DISABLE_FIND_PACKAGE_nlohmann_json=ON -DDTOF_BUILD_TESTS=OFF -DDTOF_BUILD_DRIVERS=OFF
          -DDTOF_BUILD_EXAMPLES=OFF -DDTOF_INSTALL=OFF)
set_tests_properties(configure.missing_json_fails PROPERTIES LABELS configure
  PASS_REGULAR_EXPRESSION "DTOF_BUILD_IO is ON but nlohmann-json 3.10.*nlohmann-json3-dev")
add_test(NAME configure.without_io_passes
  COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR} -B ${CMAKE_CURRENT_BINARY_DIR}/configure_without_io
          -G ${CMAKE_GENERATOR} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
          -DCMAKE_DISABLE_FIND_PACKAGE_nlohmann_json=ON -DDTOF_BUILD_TESTS=OFF -DDTOF_BUILD_DRIVERS=OFF
          -DDTOF_BUILD_EXAMPLES=OFF -DDTOF_INSTALL=OFF -DDTOF_BUILD_IO=OFF -DDTOF_BUILD_APPS=OFF)
set_tests_properties(configure.without_io_passes PROPERTIES LABELS configure
  PASS_REGULAR_EXPRESSION "Build files have been written")
