# Tests of the output module io/ and of the FEM tool solver (label fem).
cosim_add_test(NAME io_tests LABEL fem
  SOURCES test_io.cpp
  LIBRARIES cosim_io)

cosim_add_test(NAME fem_tests LABEL fem
  SOURCES fem_cases.cpp test_rectangle.cpp test_slab.cpp test_stability.cpp
          test_energy.cpp test_backends.cpp test_mesh.cpp test_dense.cpp
          test_symmetric_tiles.cpp test_temperature_bounds.cpp
  KERNEL_SOURCES test_team_pcg.cpp
  LIBRARIES cosim_fem Eigen3::Eigen)

cosim_add_test(NAME fem_cli_tests LABEL fem
  SOURCES test_cli.cpp
  LIBRARIES cosim_fem nlohmann_json::nlohmann_json)
target_compile_definitions(fem_cli_tests PRIVATE FEM_SOLVER_PATH="$<TARGET_FILE:fem_solver>"
                                                 COSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(fem_cli_tests fem_solver)

cosim_add_test(NAME fem_partner_tests LABEL fem
  SOURCES test_partner.cpp
  LIBRARIES cosim_protocol nlohmann_json::nlohmann_json)
target_compile_definitions(fem_partner_tests PRIVATE FEM_SOLVER_PATH="$<TARGET_FILE:fem_solver>")
add_dependencies(fem_partner_tests fem_solver)
