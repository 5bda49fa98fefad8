# sph_solver: the Ti6Al4V workpiece, thermo-mechanical SPH (library cosim_sph + executable).
add_library(cosim_sph
  src/config.cpp
  src/setup.cpp
  src/neighbours.cpp
  src/solver.cpp)
cosim_kernel_sources(src/neighbours.cpp src/solver.cpp)
cosim_target_defaults(cosim_sph)
target_include_directories(cosim_sph PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cosim_sph PUBLIC cosim_core)
