# fem_solver: the tool's transient heat conduction (P1 FEM), library cosim_fem and the executable.
add_library(cosim_fem
  src/mesh.cpp
  src/msh_reader.cpp
  src/tool_mesh.cpp
  src/assembly.cpp
  src/temperature_bounds.cpp
  src/explicit_bound.cpp
  src/direct_solver.cpp
  src/dense_inverse.cpp
  src/dense_solver.cpp
  src/symmetric_tiles.cpp
  src/pcg.cpp
  src/time_schemes.cpp
  src/thermal_solver.cpp
  src/fem_config.cpp
  src/tool_model.cpp
  src/run_outputs.cpp
  src/standalone_run.cpp)
cosim_kernel_sources(src/pcg.cpp src/thermal_solver.cpp src/dense_solver.cpp
                     src/symmetric_tiles.cpp)
cosim_target_defaults(cosim_fem)
target_include_directories(cosim_fem PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_SOURCE_DIR}/coupling/include)
target_link_libraries(cosim_fem PUBLIC cosim_core cosim_io cosim_coupling_scene
                        PRIVATE Eigen3::Eigen spdlog::spdlog)

# The tool partner mode needs the coupling protocol (coupling/protocol).
add_library(cosim_fem_partner src/partner_run.cpp)
cosim_target_defaults(cosim_fem_partner)
target_link_libraries(cosim_fem_partner PUBLIC cosim_fem cosim_protocol cosim_schemes PRIVATE spdlog::spdlog)

add_executable(fem_solver app/fem_solver_main.cpp)
cosim_target_defaults(fem_solver)
target_link_libraries(fem_solver PRIVATE cosim_fem_partner cosim_fem cosim_core CLI11::CLI11
                                         spdlog::spdlog)
