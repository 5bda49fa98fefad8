# The test suite: GoogleTest binaries run by ctest, labelled by area (core, protocol, fem, sph,
# contact, reference, cutting, stability). ./tests/run builds and runs it.
include(GoogleTest)

add_library(cosim_test_support INTERFACE)
target_include_directories(cosim_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(cosim_test_support INTERFACE cosim_core GTest::gtest GTest::gtest_main)

# cosim_add_test(NAME name LABEL label SOURCES ... [KERNEL_SOURCES ...] [LIBRARIES ...])
function(cosim_add_test)
  cmake_parse_arguments(T "" "NAME;LABEL;TIMEOUT" "SOURCES;KERNEL_SOURCES;LIBRARIES" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES} ${T_KERNEL_SOURCES})
  if(T_KERNEL_SOURCES)
    cosim_kernel_sources(${T_KERNEL_SOURCES})
  endif()
  cosim_target_defaults(${T_NAME})
  target_link_libraries(${T_NAME} PRIVATE cosim_test_support ${T_LIBRARIES})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  gtest_discover_tests(${T_NAME} PROPERTIES LABELS ${T_LABEL} TIMEOUT ${T_TIMEOUT}
                       DISCOVERY_TIMEOUT 60)
endfunction()

# The shipped scenes' meshes (launch/meshes/*.msh, not in git): made once by gmsh before any
# test that starts a solver on a shipped scene (FIXTURES_REQUIRED launch_meshes).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME launch_meshes COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/launch/make_meshes.py)
set_tests_properties(launch_meshes PROPERTIES FIXTURES_SETUP launch_meshes TIMEOUT 300
                     LABELS "launch;contact;reference;stability;stability-full")

foreach(area core protocol schemes fem sph contact reference launch cutting stability)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
