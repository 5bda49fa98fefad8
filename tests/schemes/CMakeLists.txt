# Tests of the coupling window scheme and the interface books (label schemes), against scripted
# partners: no solver, no channel.
cosim_add_test(NAME schemes_tests LABEL schemes TIMEOUT 60
  SOURCES test_window_scheme.cpp test_interface_books.cpp
  LIBRARIES cosim_schemes)
