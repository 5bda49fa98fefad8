# The SPH side's coupled mode (sph_solver --endpoint): the workpiece partner of the coupling.
add_library(cosim_sph_coupled coupled_config.cpp coupled_run.cpp contact_loads.cpp)
cosim_kernel_sources(contact_loads.cpp)
cosim_target_defaults(cosim_sph_coupled)
target_include_directories(cosim_sph_coupled PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cosim_sph_coupled PUBLIC cosim_sph cosim_io cosim_contact cosim_protocol)
