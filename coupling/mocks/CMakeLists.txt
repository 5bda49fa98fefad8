# Mocked coupling partners: the library (also the in-process test doubles) and mock_fem, mock_sph.
add_library(cosim_mock_partners mock_partner.cpp)
cosim_target_defaults(cosim_mock_partners)
target_include_directories(cosim_mock_partners PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cosim_mock_partners PUBLIC cosim_protocol cosim_coupling_scene PRIVATE CLI11::CLI11)

foreach(mock mock_fem mock_sph)
  add_executable(${mock} ${mock}_main.cpp)
  cosim_target_defaults(${mock})
  target_link_libraries(${mock} PRIVATE cosim_mock_partners)
endforeach()
