# Tests of the output module io/ and of the FEM tool solver (label fem).
cosim_add_test(NAME io_tests LABEL fem
  SOURCES test_io.cpp
  LIBRARIES cosim_io)

cosim_add_test(NAME fem_tests LABEL fem
  SOURCES fem_cases.cpp test_rectangle.cpp test_slab.cpp test_stability.cpp
          test_energy.cpp test_backends.cpp
  LIBRARIES cosim_fem Eigen3::Eigen)
