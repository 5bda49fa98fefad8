# Tests of the chip measures (label cutting): thickness of synthetic straight, serrated and curled
# chips, validity and input errors, the shear angle from thickness and from the strain rate.
cosim_add_test(NAME cutting_tests LABEL cutting
  SOURCES test_chip_thickness.cpp test_chip_inputs.cpp test_shear_angle.cpp
  LIBRARIES cosim_sph_cutting)
