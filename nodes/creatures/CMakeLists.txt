# The creatures, built of fields, operators and noise tracks: phyllotaxis, the anemone, the
# starfish, the anemone's escape response and its pose channels, and the creatures of a scene over time (posing,
# contact, holds, the floor, the state the checks report).
add_library(blobflow_creatures STATIC
  phyllotaxis.cpp
  anemone.cpp
  starfish.cpp
  escape_response.cpp
  response_channels.cpp
  creature_scene.cpp
)
blobflow_layer(blobflow_creatures nodes/creatures)
target_link_libraries(blobflow_creatures
  # A creature is built into Nodes; a scene's creatures are placed by tracks and report a
  # CreatureState (core).
  PUBLIC blobflow_nodes_core blobflow_tracks blobflow_core
  PRIVATE blobflow_operators blobflow_fields TBB::tbb
          blobflow_warnings)
