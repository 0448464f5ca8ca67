dtof_add_test(dtof_test_estimate SOURCES test_closed_forms.cpp test_fast_fit.cpp test_fit.cpp test_montecarlo.cpp test_uncertainty.cpp test_velocity3d.cpp LIBS dtof::dtof)
