# cosim_schemes: the coupling window scheme (serial explicit, parallel explicit, sub-cycling) and
# the interface energy books, as a unit both solvers' partner runs call; no solver inside.
add_library(cosim_schemes src/window_scheme.cpp src/interface_books.cpp)
cosim_target_defaults(cosim_schemes)
target_include_directories(cosim_schemes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cosim_schemes PUBLIC cosim_coupling_headers)
