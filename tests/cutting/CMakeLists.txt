# Tests of the cut (label cutting): the chip measures on synthetic straight, serrated and curled
# chips, their validity and input errors, the shear angle from thickness and from the strain
# rate; the cutting scene's derivation; short cuts through the launcher (test_cut.py).
cosim_add_test(NAME cutting_tests LABEL cutting
  SOURCES test_chip_thickness.cpp test_chip_inputs.cpp test_shear_angle.cpp
  LIBRARIES cosim_sph_cutting)
cosim_add_test(NAME cutting_scene_tests LABEL cutting
  SOURCES test_cutting_scene.cpp
  LIBRARIES cosim_coupling_scene cosim_sph cosim_fem)
target_compile_definitions(cutting_scene_tests PRIVATE COSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Short cuts through the launcher with the built solvers (Debian's Python: numpy, matplotlib).
set(COSIM_DEBIAN_PYTHON /usr/bin/python3)
if(NOT EXISTS ${COSIM_DEBIAN_PYTHON})
  set(COSIM_DEBIAN_PYTHON ${Python3_EXECUTABLE})
endif()
add_test(NAME cutting_through_the_launcher
         COMMAND ${COSIM_DEBIAN_PYTHON} -m unittest -v test_cut
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(cutting_through_the_launcher PROPERTIES LABELS cutting TIMEOUT 900
                     ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=2")
