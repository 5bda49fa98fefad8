# Tests of the contact library (label contact): geometry, broad phase, mechanics, thermal contact
# and the interface data, single-process, on each backend.
cosim_add_test(NAME contact_tests LABEL contact
  SOURCES test_contact_laws.cpp test_contact_parameters.cpp test_backend_agreement.cpp
  KERNEL_SOURCES test_tool_geometry.cpp test_contact_mechanics.cpp test_thermal_contact.cpp
  LIBRARIES cosim_contact)
