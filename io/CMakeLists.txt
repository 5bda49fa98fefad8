# io: the output files every run writes (CSV with units, summary.json, VTK XML for ParaView).
add_library(cosim_io
  src/atomic_file.cpp
  src/csv_writer.cpp
  src/output_folder.cpp
  src/summary_json.cpp
  src/vtk_writer.cpp)
cosim_target_defaults(cosim_io)
target_include_directories(cosim_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cosim_io PUBLIC cosim_core nlohmann_json::nlohmann_json)
