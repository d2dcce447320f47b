# The creatures, built of fields, operators and noise tracks: phyllotaxis, the anemone, the
# starfish and the anemone's escape response.
add_library(blobflow_creatures STATIC
  phyllotaxis.cpp
  anemone.cpp
  starfish.cpp
  escape_response.cpp
)
blobflow_layer(blobflow_creatures nodes/creatures)
target_link_libraries(blobflow_creatures
  PUBLIC blobflow_nodes_core  # a creature is built into Nodes
  PRIVATE blobflow_operators blobflow_fields blobflow_tracks blobflow_core TBB::tbb
          blobflow_warnings)
