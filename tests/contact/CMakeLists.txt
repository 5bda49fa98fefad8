# Tests of the contact library (label contact): geometry, broad phase, mechanics, thermal contact
# and the interface data, single-process, on each backend.
cosim_add_test(NAME contact_tests LABEL contact
  SOURCES test_contact_laws.cpp test_contact_parameters.cpp test_backend_agreement.cpp
          test_solver_contact.cpp test_near_list.cpp
  KERNEL_SOURCES test_tool_geometry.cpp test_contact_mechanics.cpp test_thermal_contact.cpp
  LIBRARIES cosim_contact)

# The SPH-FEM thermal link between the two real processes (sph_solver, fem_solver) over the real
# channel, started by launch/cosim.py: two-body test, energy, hard windows, the three schemes.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME contact_coupled_processes
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_coupled.py)
set_tests_properties(contact_coupled_processes PROPERTIES FIXTURES_REQUIRED launch_meshes LABELS contact TIMEOUT 200
                     ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;OMP_NUM_THREADS=1")

# The contact with the real SPH solver (single process): a block pressed against and dragged
# along a flat tool; CPU against CUDA; the three contact passes of the SPH step give one cut.
if(TARGET cosim_sph)
  cosim_add_test(NAME contact_sph_tests LABEL contact
    SOURCES test_sph_contact_passes.cpp
    KERNEL_SOURCES sph_block_on_tool.cpp test_sph_contact_mechanics.cpp
    LIBRARIES cosim_contact cosim_sph cosim_sph_coupled)
endif()
