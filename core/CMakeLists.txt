# What every layer may use: the Mesh value, the error types, file I/O (atomic writes, ContentHash,
# readFile, JSON input with diagnostics, the fields of its objects declared once and read through
# their declarations), the creature state sidecar, the interrupter and the one instantiation of
# OpenVDB's grid classes (openvdb_grids.h). Needs nothing else of blobflow.
add_library(blobflow_core STATIC
  atomic_file.cpp
  config_error.cpp
  creature_state.cpp
  field.cpp
  json_reader.cpp
  mesh.cpp
  openvdb_grids.cpp
)
blobflow_layer(blobflow_core core)
target_link_libraries(blobflow_core
  # mesh.h and creature_state.h hold glm vectors, json_reader.h and creature_state.h nlohmann::json,
  # interrupt.h derives from OpenVDB's util::NullInterrupter.
  PUBLIC glm::glm nlohmann_json::nlohmann_json OpenVDB::openvdb
  PRIVATE ${XXHASH_LIBRARY} blobflow_warnings)
target_include_directories(blobflow_core SYSTEM PRIVATE ${XXHASH_INCLUDE_DIR})
