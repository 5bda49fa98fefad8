# Benchmarks (not tests): each prints its figures with units and the device it ran on; results
# and commands go to docs/benchmarks.md under their area's heading. Each area adds its own lines.

# FEM tool solver: time per step, explicit and implicit, CPU against GPU on the same meshes.
add_executable(fem_bench fem_bench.cpp)
cosim_target_defaults(fem_bench)
target_link_libraries(fem_bench PRIVATE cosim_fem cosim_core CLI11::CLI11 spdlog::spdlog)

# Coupling protocol: round trip of a 2,000-node window over ipc and tcp, and the codec's cost.
if(TARGET cosim_protocol)
  add_executable(bench_protocol bench_protocol.cpp)
  cosim_target_defaults(bench_protocol)
  target_link_libraries(bench_protocol PRIVATE cosim_protocol cosim_mock_partners cosim_zmq)
endif()
