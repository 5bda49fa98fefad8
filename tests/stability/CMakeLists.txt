# The hard cases of the workpiece and the cut (label stability, docs/stability.md): the SPH side's
# maximum-principle and first-law guards, and the cut's hard cases through the launcher.
cosim_add_test(NAME stability_sph_tests LABEL stability
  SOURCES test_temperature_guard.cpp test_heat_budget.cpp
  LIBRARIES cosim_sph cosim_sph_run cosim_sph_coupled nlohmann_json::nlohmann_json)
target_include_directories(stability_sph_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/sph)
target_compile_definitions(stability_sph_tests PRIVATE COSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
