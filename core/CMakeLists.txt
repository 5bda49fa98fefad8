# core: the host/device layer (backends, device arrays, forall, parallel primitives), scene files,
# errors and exit codes, logging. Every other part of the project builds on it.
add_library(cosim_core
  src/app.cpp
  src/backend.cpp
  src/input_file.cpp
  src/memory.cpp
  src/primitives.cpp
  src/scene.cpp
  src/stop_signals.cpp
  src/progress_channel.cpp
  src/scene_keys.cpp
  src/units.cpp
  src/stream_fork.cpp)
cosim_kernel_sources(src/primitives.cpp)
cosim_target_defaults(cosim_core)
target_include_directories(cosim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cosim_core
  PUBLIC spdlog::spdlog fmt::fmt OpenMP::OpenMP_CXX
  PRIVATE tomlplusplus::tomlplusplus)
if(COSIM_HAVE_CUDA)
  target_compile_definitions(cosim_core PUBLIC COSIM_HAVE_CUDA=1)
  target_link_libraries(cosim_core PUBLIC CUDA::cudart)
  set_target_properties(cosim_core PROPERTIES CUDA_SEPARABLE_COMPILATION OFF)
endif()
