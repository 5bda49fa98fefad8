# cosim_coupling_scene: what both solvers read alike from a scene (the tool's shape, the cutting
# table's derived keys), host-only.
add_library(cosim_coupling_scene tool_shape.cpp cutting_scene.cpp scene_registry.cpp)
cosim_target_defaults(cosim_coupling_scene)
target_link_libraries(cosim_coupling_scene PUBLIC cosim_coupling_headers cosim_core)
