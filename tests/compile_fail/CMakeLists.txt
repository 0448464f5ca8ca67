# Compile-fail tests: each case must fail with its static_assert message, and
# its twin (one argument changed) must compile. The compiler is run directly
# (syntax only), so these tests never touch the build tree.
set(_src ${CMAKE_CURRENT_SOURCE_DIR}/plan_checks.cpp)
set(_cases
  "1|Offset = l - k is 0"
  "2|must be 1..16 and l >= 1"
  "3|snapping F to k/T moves it by more than SnapTolerance"
  "4|the exposure T must be positive"
  "5|the exposure holds less than one period"
  "6|is not an integer. set Fg to k/T"
  "7|is not an integer. set Fh to l/T"
  "8|exact_plan: k == l")
foreach(c IN LISTS _cases)
  string(REPLACE "|" ";" parts "${c}")
  list(GET parts 0 n)
  list(GET parts 1 msg)
  set(_cmd ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${PROJECT_SOURCE_DIR}/include)
  add_test(NAME compile_fail.plan.${n} COMMAND ${_cmd} -DDTOF_CF_CASE=${n} ${_src})
  set(msg_re "${msg}")
  set_tests_properties(compile_fail.plan.${n} PROPERTIES PASS_REGULAR_EXPRESSION "${msg_re}" LABELS compile_fail)
  add_test(NAME compile_pass.plan.${n} COMMAND ${_cmd} -DDTOF_CF_CASE=-${n} ${_src})
  set_tests_properties(compile_pass.plan.${n} PROPERTIES LABELS compile_fail)
endforeach()

# The kernels' extension points (tests/compile_fail/kernel_checks.cpp).
get_target_property(_eigen Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(_kernel_cases
  "1|input planes are float \\(electrons\\) or std::uint16_t"
  "2|these are not the input planes of this kernel"
  "3|this kernel is not \\(or more than once\\) in the table's kernel_list"
  "4|the op's inputs and outputs counts must match"
  "5|must be compiled with the instruction set's flags"
  "6|compile this file through dtof_add_isa_sources")
foreach(c IN LISTS _kernel_cases)
  string(REPLACE "|" ";" parts "${c}")
  list(GET parts 0 n)
  list(GET parts 1 msg)
  set(_cmd ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${PROJECT_SOURCE_DIR}/include)
  foreach(dir IN LISTS _eigen)
    list(APPEND _cmd -isystem ${dir})
  endforeach()
  add_test(NAME compile_fail.kernels.${n} COMMAND ${_cmd} -DDTOF_CF_CASE=${n} ${CMAKE_CURRENT_SOURCE_DIR}/kernel_checks.cpp)
  set_tests_properties(compile_fail.kernels.${n} PROPERTIES PASS_REGULAR_EXPRESSION "${msg}" LABELS compile_fail)
  add_test(NAME compile_pass.kernels.${n} COMMAND ${_cmd} -DDTOF_CF_CASE=-${n} ${CMAKE_CURRENT_SOURCE_DIR}/kernel_checks.cpp)
  set_tests_properties(compile_pass.kernels.${n} PROPERTIES LABELS compile_fail)
endforeach()
