# Benchmarks (not tests): each prints its figures with units; results go to docs/benchmarks.md.
# Each area adds its own lines below.

# Coupling protocol: round trip of a 2,000-node window over ipc and tcp, and the codec's cost.
if(TARGET cosim_protocol)
  add_executable(bench_protocol bench_protocol.cpp)
  cosim_target_defaults(bench_protocol)
  target_link_libraries(bench_protocol PRIVATE cosim_protocol cosim_mock_partners cosim_zmq)
endif()
