# coupling: the library both solvers link. Each part lives in its own folder with its own
# CMakeLists and library (protocol/ -> cosim_protocol, contact/ -> cosim_contact, ...);
# `cosim_coupling` gathers whichever parts exist. The shared headers are in include/.
add_library(cosim_coupling_headers INTERFACE)
target_include_directories(cosim_coupling_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cosim_coupling_headers INTERFACE cosim_core)

set(COSIM_COUPLING_PARTS scene protocol contact schemes mocks)
foreach(part ${COSIM_COUPLING_PARTS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

add_library(cosim_coupling INTERFACE)
target_link_libraries(cosim_coupling INTERFACE cosim_coupling_headers)
foreach(library cosim_coupling_scene cosim_protocol cosim_contact cosim_schemes)
  if(TARGET ${library})
    target_link_libraries(cosim_coupling INTERFACE ${library})
  endif()
endforeach()
