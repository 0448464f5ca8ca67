foreach(mode find_package add_subdirectory)
  add_test(NAME consumer.${mode}
    COMMAND ${CMAKE_COMMAND} -DMODE=${mode} -DSOURCE=${PROJECT_SOURCE_DIR} -DBUILD=${PROJECT_BINARY_DIR}
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${mode} -DCXX=${CMAKE_CXX_COMPILER} -DGEN=${CMAKE_GENERATOR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
  set_tests_properties(consumer.${mode} PROPERTIES LABELS consumer PASS_REGULAR_EXPRESSION "consumer velocity 10\\.0")
endforeach()
