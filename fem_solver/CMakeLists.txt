# fem_solver: the tool's transient heat conduction (P1 FEM), library cosim_fem and the executable.
add_library(cosim_fem
  src/mesh.cpp
  src/msh_reader.cpp
  src/tool_mesh.cpp
  src/assembly.cpp
  src/direct_solver.cpp
  src/pcg.cpp
  src/thermal_solver.cpp)
cosim_kernel_sources(src/pcg.cpp src/thermal_solver.cpp)
cosim_target_defaults(cosim_fem)
target_include_directories(cosim_fem PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_SOURCE_DIR}/coupling/include)
target_link_libraries(cosim_fem PUBLIC cosim_core PRIVATE Eigen3::Eigen spdlog::spdlog)
