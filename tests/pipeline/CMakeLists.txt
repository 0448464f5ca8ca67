# The library's reconstruction pipeline on captures as a real camera gives
# them: noise on, intensity planes present or removed, every layout; against
# the simulator's truth and an independently computed Cramer-Rao bound.
dtof_add_test(dtof_test_pipeline SOURCES test_pipeline.cpp LIBS dtof::io dtof::kernels_dispatch
              LABELS pipeline)
set_tests_properties(dtof_test_pipeline PROPERTIES TIMEOUT 600)

# The report: errors over steady and unsteady pixels, the noise-limited check.
dtof_add_test(dtof_test_report SOURCES test_report.cpp LIBS dtof::dtof LABELS pipeline)

# A layout defined in the test, registered and reconstructed like a built-in one.
dtof_add_test(dtof_test_toy_layout SOURCES test_toy_layout.cpp LIBS dtof::dtof LABELS pipeline)

# Calibration: a sweep of a static target fitted, then moving targets reconstructed.
dtof_add_test(dtof_test_calibration SOURCES test_calibration.cpp LIBS dtof::dtof LABELS pipeline)

# The closed forms: the same bits on any thread count, the sigma maps against the delta method.
dtof_add_test(dtof_test_closed_form SOURCES test_closed_form.cpp LIBS dtof::dtof dtof::kernels_dispatch
              LABELS pipeline)

# A sequence of captures reconstructed in one call, against the plate's motion.
dtof_add_test(dtof_test_sequence SOURCES test_sequence.cpp LIBS dtof::dtof dtof::kernels_dispatch
              LABELS pipeline)
