# Tests of the host/device layer (label core).
cosim_add_test(NAME core_tests LABEL core
  SOURCES test_scene.cpp test_scene_keys.cpp test_units.cpp test_backend.cpp test_input_file.cpp
  KERNEL_SOURCES test_primitives.cpp test_forall.cpp test_forall_lanes.cpp)
# The registry of scene keys against the solvers' readers and the shipped scenes (label core).
cosim_add_test(NAME scene_registry_tests LABEL core
  SOURCES test_scene_registry.cpp
  LIBRARIES cosim_sph_coupled cosim_fem)
target_compile_definitions(scene_registry_tests PRIVATE COSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# docs/scene_keys.md is what the key declarations print (tools/scene-keys-doc regenerates it).
add_test(NAME scene_keys_doc_is_generated COMMAND ${CMAKE_SOURCE_DIR}/tools/scene-keys-doc --check)
set_tests_properties(scene_keys_doc_is_generated PROPERTIES LABELS core TIMEOUT 60
                     ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin")
