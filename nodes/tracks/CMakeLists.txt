# Tracks (values over time: keys, curves, noise, matrices, combinations), their kind table, and
# the node templates that bind tracks to a node type's parameters and pose them at a time.
add_library(blobflow_tracks STATIC
  track.cpp
  curve_track.cpp
  noise_track.cpp
  node_template.cpp
)
blobflow_layer(blobflow_tracks nodes/tracks)
target_link_libraries(blobflow_tracks
  PUBLIC blobflow_nodes_core  # track.h's vectors; a template holds a NodeType and poses Nodes
  PRIVATE blobflow_core blobflow_warnings)
