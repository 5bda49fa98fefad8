# Benchmarks (not tests): one folder per area, each with its own CMakeLists; results are recorded
# in docs/benchmarks.md with the command, the machine and the date.
foreach(area core protocol fem sph contact)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
