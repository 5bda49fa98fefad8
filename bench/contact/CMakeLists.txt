# Benchmark of the contact kernels (broad phase, narrow phase, mechanics, thermal accumulation).
add_executable(bench_contact bench_contact.cpp)
cosim_target_defaults(bench_contact)
target_link_libraries(bench_contact PRIVATE cosim_contact CLI11::CLI11)
