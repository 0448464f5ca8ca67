# The simulator on its own: random variates, scene geometry, the renderer and sensor.
dtof_add_test(dtof_test_sim
  SOURCES test_random.cpp test_objects.cpp test_render.cpp
  LIBS dtof::dtof
  LABELS sim)

# Simulations reconstructed by the tool's pipeline: against the truth, and
# against the Cramer-Rao bound with noise.
if(DTOF_HAVE_IO)
  dtof_add_test(dtof_test_sim_reconstruct
    SOURCES test_truth.cpp test_noise.cpp
    LIBS dtof::io dtof::kernels_dispatch
    LABELS sim)
endif()
