# coupling: the library both solvers link (interface data model, contact law, wire protocol,
# coupling schemes); each part joins the build once its folder exists.
foreach(part contact protocol)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
