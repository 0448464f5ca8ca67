# The simulator on its own: random variates, scene geometry, the renderer and sensor,
# the rig's hidden physics, and the calibration sweep's description.
dtof_add_test(dtof_test_sim
  SOURCES test_random.cpp test_objects.cpp test_render.cpp test_rig.cpp test_sweep.cpp
    test_unsteady.cpp
  LIBS dtof::dtof
  LABELS sim)

# Simulations reconstructed by the tool's pipeline: against the truth, and
# against the Cramer-Rao bound with noise.
if(DTOF_HAVE_IO)
  dtof_add_test(dtof_test_sim_reconstruct
    SOURCES test_truth.cpp test_noise.cpp
    LIBS dtof::io dtof::kernels_dispatch
    LABELS sim)
  # One translation unit: both files instantiate the whole pipeline, the
  # renderer and the writer, which is most of their compile time.
  set_target_properties(dtof_test_sim_reconstruct PROPERTIES UNITY_BUILD ON)
  # Simulated sequences: frames rendered later, written as a sequence folder.
  dtof_add_test(dtof_test_sim_sequence SOURCES test_sequence.cpp LIBS dtof::io LABELS sim)
endif()

# Sensor layouts compared on one scene: the edge-spread and schedule measures
# on known inputs, and the three built-in layouts on the slanted moving edge.
dtof_add_test(dtof_test_sim_layouts
  SOURCES test_layout_comparison.cpp
  LIBS dtof::dtof dtof::kernels_dispatch
  LABELS sim)
