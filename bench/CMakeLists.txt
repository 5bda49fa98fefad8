# Benchmarks (not tests): each prints a table with units and the device it ran on. Results and
# commands go into docs/benchmarks.md under their area's heading.
add_executable(fem_bench fem_bench.cpp)
cosim_target_defaults(fem_bench)
target_link_libraries(fem_bench PRIVATE cosim_fem cosim_core CLI11::CLI11 spdlog::spdlog)
