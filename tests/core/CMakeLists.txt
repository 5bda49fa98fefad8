# Tests of the host/device layer (label core).
cosim_add_test(NAME core_tests LABEL core
  SOURCES test_scene.cpp test_scene_keys.cpp test_units.cpp test_backend.cpp test_input_file.cpp
  KERNEL_SOURCES test_primitives.cpp test_forall.cpp test_forall_lanes.cpp)
