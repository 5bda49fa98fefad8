# sph_solver: the Ti6Al4V workpiece, thermo-mechanical SPH (library cosim_sph + executable).
add_library(cosim_sph
  src/config.cpp
  src/setup.cpp
  src/log.cpp
  src/neighbours.cpp
  src/energies.cpp
  src/solver.cpp)
cosim_kernel_sources(src/neighbours.cpp src/energies.cpp src/solver.cpp)
cosim_target_defaults(cosim_sph)
target_include_directories(cosim_sph PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cosim_sph PUBLIC cosim_core cosim_coupling_headers)

# The standalone run and its outputs (summary.json, CSV, VTU/PVD through cosim_io).
add_library(cosim_sph_run src/run.cpp src/particle_outputs.cpp)
cosim_target_defaults(cosim_sph_run)
target_link_libraries(cosim_sph_run PUBLIC cosim_sph cosim_io)

add_executable(sph_solver app/sph_solver_main.cpp)
cosim_target_defaults(sph_solver)
add_subdirectory(cutting)
add_subdirectory(coupled)
target_link_libraries(sph_solver PRIVATE cosim_sph_run cosim_sph_coupled CLI11::CLI11)
