# Subframe alignment: the flow and the warp against closed-form fields.
dtof_add_test(dtof_test_align SOURCES test_flow.cpp LIBS dtof::dtof LABELS align)

# Simulated staggered subframes of a laterally moving object, reconstructed
# by the tool's pipeline without and with alignment, against the truth.
if(DTOF_HAVE_IO)
  dtof_add_test(dtof_test_align_reconstruct SOURCES test_subframes.cpp LIBS dtof::io dtof::kernels_dispatch
                LABELS align)
endif()
