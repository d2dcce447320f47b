# File formats: one file pair per format (vdb, obj and ply mesh caches, glTF with Draco, USD).
add_library(blobflow_formats STATIC
  obj.cpp
  ply.cpp
  vdb.cpp
  vdb_structure.cpp
  gltf.cpp
  gltf_part.cpp
  usd.cpp
)
blobflow_layer(blobflow_formats exporters/formats)
target_compile_definitions(blobflow_formats PRIVATE
  TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE)
target_link_libraries(blobflow_formats
  PUBLIC blobflow_core OpenVDB::openvdb  # the writers take core's Mesh and interrupter, vdb.h grids
  PRIVATE TinyGLTF::TinyGLTF draco::draco TBB::tbb nlohmann_json::nlohmann_json blobflow_warnings)
