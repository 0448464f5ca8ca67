# Subframe alignment: the flow and the warp against closed-form fields.
dtof_add_test(dtof_test_align SOURCES test_flow.cpp LIBS dtof::dtof LABELS align)

# Simulated staggered subframes of a laterally moving object, reconstructed
# by the tool's pipeline without and with alignment, against the truth.
if(TARGET dtof_tool_core)
  dtof_add_test(dtof_test_align_reconstruct SOURCES test_subframes.cpp LIBS dtof_tool_core
                LABELS align)
endif()
