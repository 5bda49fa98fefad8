# Numerical stability on hard cases (docs/stability.md). The thermal coupling: the matrix's
# representative part and its hard cases (label stability, in CI); the whole matrix (label
# stability-full, about an hour on 2 cores: run by ./tests/run -L stability-full, skipped otherwise).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
set(stability_env "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1")
add_test(NAME stability_coupling_matrix
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/coupling_matrix.py)
add_test(NAME stability_coupling_hard_cases
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_coupling_hard_cases.py)
# The workpiece's guards in coupled runs: the heat given back, its replay, the body force's work.
add_test(NAME stability_workpiece_guards
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_workpiece_guards.py)
set_tests_properties(stability_coupling_matrix stability_coupling_hard_cases
                     stability_workpiece_guards PROPERTIES
                     FIXTURES_REQUIRED launch_meshes LABELS stability TIMEOUT 300
                     ENVIRONMENT "${stability_env}")
add_test(NAME stability_coupling_matrix_full
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/coupling_matrix.py --full
                 --skip-unless-asked)
set_tests_properties(stability_coupling_matrix_full PROPERTIES
                     FIXTURES_REQUIRED launch_meshes LABELS stability-full TIMEOUT 5400
                     SKIP_RETURN_CODE 77 ENVIRONMENT "${stability_env}")

# The hard cases of the workpiece and the cut (label stability, docs/stability.md): the SPH side's
# maximum-principle and first-law guards, and the cut's hard cases through the launcher.
cosim_add_test(NAME stability_sph_tests LABEL stability
  SOURCES test_temperature_guard.cpp test_heat_budget.cpp
  LIBRARIES cosim_sph cosim_sph_run cosim_sph_coupled nlohmann_json::nlohmann_json)
target_include_directories(stability_sph_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/sph)
target_compile_definitions(stability_sph_tests PRIVATE COSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# The rubber rings with and without artificial stress (tests/sph/test_rings.cpp, label sph too).
add_test(NAME stability.RubberRings COMMAND sph_rings_tests)
set_tests_properties(stability.RubberRings PROPERTIES LABELS stability TIMEOUT 300
                     ENVIRONMENT "OMP_NUM_THREADS=1")
# The cut's hard cases through the launcher and sph_solver (test_cut_hard_cases.py), one ctest test
# per case; Debian's Python as the cut's tests use it.
set(COSIM_STABILITY_PYTHON /usr/bin/python3)
if(NOT EXISTS ${COSIM_STABILITY_PYTHON})
  set(COSIM_STABILITY_PYTHON ${Python3_EXECUTABLE})
endif()
foreach(case CutAt1000MetresPerMinute ParticlesTenTimesCoarserThanTheToolMesh
             ParticlesTenTimesFinerThanTheToolMesh EdgeRadiusBelowTheSpacing
             ToolStartingInsideTheWorkpiece ParticleLeavingTheDomain ShippedScenesUntripped)
  add_test(NAME stability.${case}
           COMMAND ${COSIM_STABILITY_PYTHON} -m unittest -v test_cut_hard_cases.${case}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(stability.${case} PROPERTIES LABELS stability TIMEOUT 300
                       ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1"
                       FIXTURES_REQUIRED launch_meshes)
endforeach()
