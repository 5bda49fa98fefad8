# schemas: the wire format. flatc compiles coupling.fbs into the build tree at build time
# (generated code is never committed); link `cosim_schemas` to include "coupling_generated.h".
set(COSIM_SCHEMA_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${COSIM_SCHEMA_OUT}/coupling_generated.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${COSIM_SCHEMA_OUT}
  COMMAND ${FLATC_EXECUTABLE} --cpp --scoped-enums -o ${COSIM_SCHEMA_OUT}
          ${CMAKE_CURRENT_SOURCE_DIR}/coupling.fbs
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/coupling.fbs
  COMMENT "flatc: schemas/coupling.fbs")
add_custom_target(cosim_schemas_generate DEPENDS ${COSIM_SCHEMA_OUT}/coupling_generated.h)
add_library(cosim_schemas INTERFACE)
add_dependencies(cosim_schemas cosim_schemas_generate)
target_include_directories(cosim_schemas INTERFACE ${COSIM_SCHEMA_OUT} ${FLATBUFFERS_INCLUDE_DIR})
