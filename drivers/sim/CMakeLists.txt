# dtof::sim_camera: a camera whose frames are rendered on request
# (simulated_camera.hpp) and the renderer that asks the simulator (dtof/sim)
# for them (sim_renderer.hpp). A target of its own so that dtof::drivers
# does not compile or depend on the simulator.
add_library(dtof_sim_camera
  src/simulated_camera.cpp
  src/sim_renderer.cpp)
add_library(dtof::sim_camera ALIAS dtof_sim_camera)
set_target_properties(dtof_sim_camera PROPERTIES EXPORT_NAME sim_camera POSITION_INDEPENDENT_CODE ON
                                                 VERSION ${PROJECT_VERSION}
                                                 SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_compile_features(dtof_sim_camera PUBLIC cxx_std_20)
target_include_directories(dtof_sim_camera PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dtof_sim_camera PUBLIC dtof::drivers dtof::dtof)
