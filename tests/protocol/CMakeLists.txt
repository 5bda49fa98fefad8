# Tests of the coupling protocol (label protocol): codec, channel rules, sessions in process,
# and real mock_fem / mock_sph processes; plus a bounded libFuzzer run of the decoder.
cosim_add_test(NAME protocol_tests LABEL protocol TIMEOUT 120
  SOURCES test_codec.cpp test_sessions.cpp test_processes.cpp
  LIBRARIES cosim_protocol cosim_mock_partners cosim_schemas)
add_dependencies(protocol_tests mock_fem mock_sph coupling_keygen)
target_compile_definitions(protocol_tests PRIVATE
  COSIM_MOCK_FEM="$<TARGET_FILE:mock_fem>"
  COSIM_MOCK_SPH="$<TARGET_FILE:mock_sph>"
  COSIM_KEYGEN="$<TARGET_FILE:coupling_keygen>"
  COSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The libFuzzer harness of the decoder, compiled by clang++ whatever the project's compiler (the
# sources it needs are plain C++ with no other dependency), run for 30 s by ctest.
find_program(COSIM_CLANGXX NAMES clang++ clang++-14)
if(COSIM_CLANGXX AND NOT COSIM_SANITIZE)
  set(fuzz_sources
    ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_decoder.cpp
    ${PROJECT_SOURCE_DIR}/coupling/protocol/wire_codec.cpp
    ${PROJECT_SOURCE_DIR}/coupling/protocol/protocol_errors.cpp
    ${PROJECT_SOURCE_DIR}/core/src/units.cpp)
  set(fuzzer ${CMAKE_BINARY_DIR}/bin/protocol_fuzz_decoder)
  add_custom_command(OUTPUT ${fuzzer}
    COMMAND ${COSIM_CLANGXX} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=undefined
            -I${PROJECT_SOURCE_DIR}/core/include -I${PROJECT_SOURCE_DIR}/coupling/include
            -I${CMAKE_BINARY_DIR}/schemas/generated -I${FLATBUFFERS_INCLUDE_DIR}
            ${fuzz_sources} -o ${fuzzer}
    DEPENDS ${fuzz_sources} ${CMAKE_BINARY_DIR}/schemas/generated/coupling_generated.h
    COMMENT "clang++ libFuzzer: protocol_fuzz_decoder")
  add_custom_target(protocol_fuzz_decoder ALL DEPENDS ${fuzzer})
  add_dependencies(protocol_fuzz_decoder cosim_schemas_generate)
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus)
  file(MAKE_DIRECTORY ${corpus})
  set(COSIM_FUZZ_SECONDS 30 CACHE STRING "Seconds the protocol decoder is fuzzed in ctest")
  add_test(NAME protocol_fuzz_decoder
    COMMAND ${fuzzer} -max_total_time=${COSIM_FUZZ_SECONDS} -rss_limit_mb=2048 -print_final_stats=1
            -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/fuzz_crash- ${corpus}
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_regressions)
  set_tests_properties(protocol_fuzz_decoder PROPERTIES LABELS "protocol;fuzz" TIMEOUT 180)
endif()

# One layout of the window's segment terms: the header, the schema and the Python wire module.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME protocol_interface_terms
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_interface_terms.py)
set_tests_properties(protocol_interface_terms PROPERTIES LABELS "protocol" TIMEOUT 30)

# A hostile partner written from docs/protocol.md alone (hostile_partner.py, Debian's python3 with
# python3-zmq and python3-flatbuffers, flatc --python at test time) against the real solvers:
# sph_solver against a hostile tool, fem_solver against a hostile workpiece (labels protocol and
# hostile): every case ends with exit 3 and a message naming the field or fault within seconds.
find_program(COSIM_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(COSIM_SYSTEM_PYTHON)
  add_test(NAME protocol_hostile_partner
           COMMAND ${COSIM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_hostile_partner.py)
  set_tests_properties(protocol_hostile_partner PROPERTIES FIXTURES_REQUIRED launch_meshes
                       LABELS "protocol;hostile" TIMEOUT 180
                       ENVIRONMENT "COSIM_BIN=${CMAKE_BINARY_DIR}/bin;COSIM_SYSTEM_PYTHON=${COSIM_SYSTEM_PYTHON};OMP_NUM_THREADS=1")
endif()
