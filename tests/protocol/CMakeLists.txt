# Tests of the coupling protocol (label protocol): codec, channel rules, sessions in process,
# and real mock_fem / mock_sph processes; plus a bounded libFuzzer run of the decoder.
cosim_add_test(NAME protocol_tests LABEL protocol TIMEOUT 120
  SOURCES test_codec.cpp test_sessions.cpp test_processes.cpp
  LIBRARIES cosim_protocol cosim_mock_partners cosim_schemas)
add_dependencies(protocol_tests mock_fem mock_sph coupling_keygen)
target_compile_definitions(protocol_tests PRIVATE
  COSIM_MOCK_FEM="$<TARGET_FILE:mock_fem>"
  COSIM_MOCK_SPH="$<TARGET_FILE:mock_sph>"
  COSIM_KEYGEN="$<TARGET_FILE:coupling_keygen>")
