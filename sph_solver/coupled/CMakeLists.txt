# The SPH side's runs with a tool (sph_solver --endpoint: the workpiece partner of the coupling;
# sph_solver alone on a scene with a tool: a rigid tool in this process).
add_library(cosim_sph_coupled coupled_config.cpp coupled_run.cpp contact_driver.cpp loop_contact.cpp
                              contact_loads.cpp cut_record.cpp reply_bounds.cpp run_windows.cpp
                              tool_partner.cpp)
cosim_kernel_sources(contact_loads.cpp loop_contact.cpp)
cosim_target_defaults(cosim_sph_coupled)
target_include_directories(cosim_sph_coupled PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The SPH loop templates, compiled here with the contact (loop_contact.cpp).
target_include_directories(cosim_sph_coupled PRIVATE ${PROJECT_SOURCE_DIR}/sph_solver/src)
target_link_libraries(cosim_sph_coupled PUBLIC cosim_sph cosim_sph_run cosim_io cosim_contact cosim_schemes
                                               cosim_protocol cosim_coupling_scene
                                               cosim_sph_cutting)
