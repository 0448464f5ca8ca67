dtof_add_test(dtof_test_calibrate SOURCES test_curves.cpp test_static_offset.cpp test_phase_response.cpp test_rig_model.cpp test_paper_method.cpp LIBS dtof::dtof)
