# sph_solver/cutting: chip measures of a cut from particle positions (chip thickness, shear
# angle); host-only library cosim_sph_cutting, used by post-processing and tests.
add_library(cosim_sph_cutting chip_geometry.cpp shear_zone.cpp)
cosim_target_defaults(cosim_sph_cutting)
target_include_directories(cosim_sph_cutting PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cosim_sph_cutting PUBLIC cosim_core)
