# Numerical stability on hard cases (docs/stability.md): the coupling matrix's representative part
# and the hard cases (label stability, in CI); the whole matrix (label stability-full, about
# half an hour on 2 cores: run by ./tests/run -L stability-full, skipped otherwise).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
set(stability_env "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1")
add_test(NAME stability_coupling_matrix
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/coupling_matrix.py)
add_test(NAME stability_coupling_hard_cases
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_coupling_hard_cases.py)
set_tests_properties(stability_coupling_matrix stability_coupling_hard_cases PROPERTIES
                     FIXTURES_REQUIRED launch_meshes LABELS stability TIMEOUT 300
                     ENVIRONMENT "${stability_env}")
add_test(NAME stability_coupling_matrix_full
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/coupling_matrix.py --full
                 --skip-unless-asked)
set_tests_properties(stability_coupling_matrix_full PROPERTIES
                     FIXTURES_REQUIRED launch_meshes LABELS stability-full TIMEOUT 5400
                     SKIP_RETURN_CODE 77 ENVIRONMENT "${stability_env}")
