# cosim_contact: the particle-tool contact law (geometry, broad phase, penalty and friction,
# thermal contact and its interface accumulation), one source for the CPU and CUDA backends.
add_library(cosim_contact
  src/tool_boundary.cpp
  src/tool_outline.cpp
  src/segment_grid.cpp
  src/contact_parameters.cpp
  src/interface_accumulator.cpp
  src/contact_model.cpp
  src/solver_particles.cpp
  src/near_list.cpp)
cosim_kernel_sources(src/segment_grid.cpp src/contact_model.cpp src/solver_particles.cpp
                     src/near_list.cpp src/interface_accumulator.cpp)
cosim_target_defaults(cosim_contact)
target_include_directories(cosim_contact PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_link_libraries(cosim_contact PUBLIC cosim_core)
