# Consumers are built with the same compiler and flags as this build (a sanitized
# static drivers library needs the sanitizer runtime at link time).
foreach(mode find_package add_subdirectory)
  add_test(NAME consumer.${mode}
    COMMAND ${CMAKE_COMMAND} -DMODE=${mode} -DSOURCE=${PROJECT_SOURCE_DIR} -DBUILD=${PROJECT_BINARY_DIR}
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${mode} -DCXX=${CMAKE_CXX_COMPILER} -DGEN=${CMAKE_GENERATOR}
            "-DFLAGS=${CMAKE_CXX_FLAGS}" "-DLDFLAGS=${CMAKE_EXE_LINKER_FLAGS}"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
  set_tests_properties(consumer.${mode} PROPERTIES LABELS consumer PASS_REGULAR_EXPRESSION "consumer velocity 10\\.0")
endforeach()

if(TARGET dtof_drivers)
  add_test(NAME consumer.find_package_drivers
    COMMAND ${CMAKE_COMMAND} -DMODE=find_package_drivers -DPROJECT_DIR=drivers_project -DSOURCE=${PROJECT_SOURCE_DIR}
            -DBUILD=${PROJECT_BINARY_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/find_package_drivers
            -DCXX=${CMAKE_CXX_COMPILER} -DGEN=${CMAKE_GENERATOR}
            "-DFLAGS=${CMAKE_CXX_FLAGS}" "-DLDFLAGS=${CMAKE_EXE_LINKER_FLAGS}" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
  set_tests_properties(consumer.find_package_drivers PROPERTIES LABELS consumer
                       PASS_REGULAR_EXPRESSION "drivers: exit 0")
endif()

# The pipeline through an installed dtof: find_package(dtof COMPONENTS io kernels).
if(TARGET dtof_io AND TARGET dtof_kernels_dispatch)
  add_test(NAME consumer.find_package_pipeline
    COMMAND ${CMAKE_COMMAND} -DMODE=find_package_pipeline -DPROJECT_DIR=pipeline_project -DSOURCE=${PROJECT_SOURCE_DIR}
            -DBUILD=${PROJECT_BINARY_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/find_package_pipeline
            -DCXX=${CMAKE_CXX_COMPILER} -DGEN=${CMAKE_GENERATOR}
            "-DFLAGS=${CMAKE_CXX_FLAGS}" "-DLDFLAGS=${CMAKE_EXE_LINKER_FLAGS}" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
  set_tests_properties(consumer.find_package_pipeline PROPERTIES LABELS consumer
                       PASS_REGULAR_EXPRESSION "pipeline consumer: .*: ok")
endif()

# A kernel of one's own built per instruction set with dtof_add_isa_sources, through an
# installed dtof and through add_subdirectory.
if(TARGET dtof_kernels_dispatch)
  foreach(mode find_package_kernel add_subdirectory_kernel)
    add_test(NAME consumer.${mode}
      COMMAND ${CMAKE_COMMAND} -DMODE=${mode} -DPROJECT_DIR=kernel_project -DSOURCE=${PROJECT_SOURCE_DIR}
              -DBUILD=${PROJECT_BINARY_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${mode}
              -DCXX=${CMAKE_CXX_COMPILER} -DGEN=${CMAKE_GENERATOR}
              "-DFLAGS=${CMAKE_CXX_FLAGS}" "-DLDFLAGS=${CMAKE_EXE_LINKER_FLAGS}" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
    set_tests_properties(consumer.${mode} PROPERTIES LABELS consumer
                         PASS_REGULAR_EXPRESSION "kernel consumer: .*: ok")
  endforeach()
endif()
