# Tests of the output module io/ and of the FEM tool solver (label fem).
cosim_add_test(NAME io_tests LABEL fem
  SOURCES test_io.cpp
  LIBRARIES cosim_io)
