# Scene loading: scene files, tracks, the creature sections and the input limits, into a Scene.
add_library(blobflow_config STATIC
  scene.cpp
  track_reader.cpp
  creature_reader.cpp
  load_limits.cpp
)
blobflow_layer(blobflow_config pipeline/config)
target_link_libraries(blobflow_config
  # A Scene holds node templates and tracks, its creature sections the creatures' settings, and
  # it is loaded against a registry (the built-in one by default); its readers take core's
  # JsonObjectReader and sinks.
  PUBLIC blobflow_operators blobflow_tracks blobflow_creatures blobflow_nodes_core blobflow_core
  PRIVATE blobflow_warnings blobflow_cold)
