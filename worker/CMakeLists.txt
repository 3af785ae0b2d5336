# The engine: mesh input and subdivision, patch hierarchy, token relaxation, point hierarchy.
# Hot loops run on flat arrays; OpenMesh is used for input only.
add_library(stipple_engine
  mesh/surface_mesh.cpp
)
target_include_directories(stipple_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_engine PUBLIC stipple_proto Threads::Threads PRIVATE OpenMeshCore)
stipple_target_defaults(stipple_engine)
