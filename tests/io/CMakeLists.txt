if(NOT DTOF_HAVE_IO)
  return()
endif()

dtof_add_test(dtof_test_io
  SOURCES test_npy.cpp test_capture.cpp test_atomic.cpp test_png.cpp test_png_strict.cpp png_second_tu.cpp
          test_hostile_input.cpp test_calibration.cpp test_sequence.cpp test_apng.cpp
  LIBS dtof::io
  LABELS io)
