# Reference tests (label reference). The FEniCSx partner's own tests run with Debian's
# /usr/bin/python3 (dolfinx, zmq, flatbuffers); without them they exit 77, which ctest reports
# as skipped.
set(COSIM_FENICSX_TEST_ENV "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1"
    "PYTHONPATH=${CMAKE_SOURCE_DIR}/fem_fenicsx:${CMAKE_BINARY_DIR}/python")
foreach(fenicsx_test
        "fenicsx_scene_hash_rules|test_fenicsx_scene_hash.py|CanonicalText"
        "fenicsx_scene_hash_same_as_cpp|test_fenicsx_scene_hash.py|SameAsCpp"
        "fenicsx_wire_decoder|test_fenicsx_wire.py|"
        "fenicsx_protocol_with_mock_sph|test_fenicsx_protocol.py|"
        "fenicsx_robin_slab_and_energy|test_fenicsx_physics.py|"
        "fenicsx_full_disk|test_fenicsx_full_disk.py|")
  string(REPLACE "|" ";" parts "${fenicsx_test}")
  list(GET parts 0 name)
  list(GET parts 1 file)
  list(GET parts 2 selection)
  add_test(NAME ${name} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/${file} ${selection}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED launch_meshes LABELS reference TIMEOUT 180 SKIP_RETURN_CODE 77
                       ENVIRONMENT "${COSIM_FENICSX_TEST_ENV}")
endforeach()
# The partner's outputs on a full disk (a small tmpfs where root can mount one, a file-size limit)
# are also among the hostile cases.
set_tests_properties(fenicsx_full_disk PROPERTIES LABELS "reference;hostile")
# The cross-check of the FEM sides (cpu, gpu where present, reference, fenicsx) on the two-body
# scene with the real sph_solver, through the launcher; prints the table of differences.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME fem_sides_cross_check
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_cross_check.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(fem_sides_cross_check PROPERTIES FIXTURES_REQUIRED launch_meshes LABELS reference TIMEOUT 600
                     ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1")
# The FEniCSx partner's defaults, ranges and choices against fem_solver's key declarations (only
# the standard library: runs without dolfinx).
add_test(NAME fenicsx_keys_same_as_fem_solver
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_fenicsx_keys.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(fenicsx_keys_same_as_fem_solver PROPERTIES LABELS "reference;core" TIMEOUT 60
                     ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin")
