# Scene loading: scene files, tracks, the creature sections and the input limits, into a Scene.
add_library(blobflow_config STATIC
  scene.cpp
  track_reader.cpp
  creature_scene.cpp
  load_limits.cpp
)
blobflow_layer(blobflow_config pipeline/config)
target_link_libraries(blobflow_config
  # A Scene holds node templates and tracks; its readers take core's JsonObjectReader and sinks.
  PUBLIC blobflow_nodes blobflow_core
  PRIVATE blobflow_warnings)
