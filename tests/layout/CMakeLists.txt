dtof_add_test(dtof_test_layout SOURCES test_view.cpp test_layouts.cpp test_custom_layout.cpp test_arrangement.cpp LIBS dtof::dtof)
# The custom-layout example recovers the velocity of its synthetic capture.
if(TARGET dtof_custom_layout)
  add_test(NAME example.custom_layout COMMAND dtof_custom_layout)
  set_tests_properties(example.custom_layout PROPERTIES
    PASS_REGULAR_EXPRESSION "recovered v = 12\\.500 m/s \\(true 12\\.500 m/s\\)")
endif()
if(TARGET dtof_custom_layout)
  add_test(NAME example.custom_layout.exit_code COMMAND dtof_custom_layout)
endif()
