# Tests of the contact library (label contact): geometry, broad phase, mechanics, thermal contact
# and the interface data, single-process, on each backend.
cosim_add_test(NAME contact_tests LABEL contact
  SOURCES test_contact_laws.cpp test_contact_parameters.cpp test_backend_agreement.cpp
          test_solver_contact.cpp
  KERNEL_SOURCES test_tool_geometry.cpp test_contact_mechanics.cpp test_thermal_contact.cpp
  LIBRARIES cosim_contact)

# The contact with the real SPH solver (single process): a block pressed against and dragged
# along a flat tool; CPU against CUDA.
if(TARGET cosim_sph)
  cosim_add_test(NAME contact_sph_tests LABEL contact
    KERNEL_SOURCES sph_block_on_tool.cpp test_sph_contact_mechanics.cpp
    LIBRARIES cosim_contact cosim_sph)
endif()
