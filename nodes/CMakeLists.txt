# The BlobTree: primitives, field functions, operators, warps; tracks; node registry and templates.
add_library(blobflow_nodes STATIC
  field_function.cpp
  material.cpp
  primitives.cpp
  operators.cpp
  transform.cpp
  warps.cpp
  blends.cpp
  refinement.cpp
  contact.cpp
  bumps.cpp
  phyllotaxis.cpp
  anemone.cpp
  starfish.cpp
  escape_response.cpp
  track.cpp
  curve_track.cpp
  noise_track.cpp
  node_registry.cpp
  node_template.cpp
  flat_tree.cpp
)
blobflow_layer(blobflow_nodes nodes)
target_link_libraries(blobflow_nodes PUBLIC glm::glm PRIVATE blobflow_core TBB::tbb blobflow_warnings)
