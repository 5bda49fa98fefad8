# Tests of the launcher's process supervision, with scripted stand-ins for the solvers (label launch).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME launcher_supervision
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_launcher
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(launcher_supervision PROPERTIES FIXTURES_REQUIRED launch_meshes LABELS launch TIMEOUT 120)
# The launcher with the built solvers and mocks: scenes validate, bad scenes, failing partners.
add_test(NAME launcher_with_solvers
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_launcher_solvers
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(launcher_with_solvers PROPERTIES FIXTURES_REQUIRED launch_meshes LABELS "launch;contact" TIMEOUT 120
                     ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1")
# Device placement: --devices of the launcher, --device of the solvers, the summaries' placement
# record, the placement benchmark's logic (CPU; the GPU parts where a device is visible).
add_test(NAME launcher_devices
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_devices
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(launcher_devices PROPERTIES FIXTURES_REQUIRED launch_meshes LABELS launch TIMEOUT 120
                     ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1")
# Hostile stops and faults with the built solvers: the launcher killed or stopped mid-run, a side
# killed, a full disk (a tmpfs where one can be mounted, else skipped; a file-size limit).
add_test(NAME launcher_hostile
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_hostile
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(launcher_hostile PROPERTIES FIXTURES_REQUIRED launch_meshes LABELS "launch;hostile" TIMEOUT 300
                     ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1")
# The scene-fuzz corpus (label hostile): mutations of every shipped scene from a fixed seed through
# sph_solver --check, fem_solver --check and the launcher's --check: 0 or 2 naming the file and a
# line or key, never 1, a signal or a hang.
add_test(NAME launch_scene_fuzz
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_scene_fuzz.py)
set_tests_properties(launch_scene_fuzz PROPERTIES FIXTURES_REQUIRED launch_meshes LABELS "launch;hostile" TIMEOUT 300
                     ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1")
