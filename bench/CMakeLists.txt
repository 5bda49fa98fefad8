# Benchmarks (not run by ctest): each prints its results with units and the device name.
# Results go into docs/benchmarks.md with the command, the machine and the date.

# cosim_add_benchmark(NAME name SOURCES ... [KERNEL_SOURCES ...] [LIBRARIES ...])
function(cosim_add_benchmark)
  cmake_parse_arguments(B "" "NAME" "SOURCES;KERNEL_SOURCES;LIBRARIES" ${ARGN})
  add_executable(${B_NAME} ${B_SOURCES} ${B_KERNEL_SOURCES})
  if(B_KERNEL_SOURCES)
    cosim_kernel_sources(${B_KERNEL_SOURCES})
  endif()
  cosim_target_defaults(${B_NAME})
  target_link_libraries(${B_NAME} PRIVATE cosim_core ${B_LIBRARIES})
endfunction()

cosim_add_benchmark(NAME bench_primitives KERNEL_SOURCES bench_primitives.cpp)

# FEM tool solver: time per step, explicit and implicit, CPU against GPU on the same meshes.
cosim_add_benchmark(NAME fem_bench SOURCES fem_bench.cpp
                    LIBRARIES cosim_fem CLI11::CLI11 spdlog::spdlog)

# Coupling protocol: round trip of a 2,000-node window over ipc and tcp, and the codec's cost.
if(TARGET cosim_protocol)
  cosim_add_benchmark(NAME bench_protocol SOURCES bench_protocol.cpp
                      LIBRARIES cosim_protocol cosim_mock_partners cosim_zmq)
endif()

# The contact kernels (broad + narrow phase, mechanics, thermal accumulation): docs/contact.md.
if(TARGET cosim_contact)
  cosim_add_benchmark(NAME bench_contact SOURCES contact/bench_contact.cpp
                      LIBRARIES cosim_contact CLI11::CLI11)
endif()

# The SPH workpiece solver: time per step by size and precision, neighbour-search share.
if(TARGET cosim_sph)
  cosim_add_benchmark(NAME bench_sph SOURCES bench_sph.cpp LIBRARIES cosim_sph CLI11::CLI11)
endif()

# The SPH step with the contact in its hook (150k and 4k particles, ~300 tool segments): contact
# and exposed channel time as a share of the SPH step for windows of N steps.
if(TARGET cosim_sph AND TARGET cosim_contact)
  cosim_add_benchmark(NAME bench_sph_contact SOURCES contact/bench_sph_contact.cpp
                      LIBRARIES cosim_sph cosim_contact cosim_sph_coupled CLI11::CLI11)
endif()

# A kernel timeline of any of the project's CUDA programs (CUPTI, loaded with
# CUDA_INJECTION64_PATH; bench/gpu/kernel_timeline.py reads it): where a step's time goes.
if(COSIM_HAVE_CUDA AND TARGET CUDA::cupti)
  add_library(cosim_kernel_trace SHARED gpu/kernel_trace.cpp)
  target_link_libraries(cosim_kernel_trace PRIVATE CUDA::cupti)
  set_target_properties(cosim_kernel_trace PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                                                      ${CMAKE_BINARY_DIR}/lib)
endif()
