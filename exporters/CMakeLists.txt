# File formats: one file pair per format. Sees meshes and grids only, never config or nodes.
add_library(blobflow_exporters STATIC
  obj.cpp
  ply.cpp
  vdb.cpp
  vdb_structure.cpp
  gltf.cpp
  gltf_part.cpp
  usd.cpp
  svg_plot.cpp
  png.cpp
  movie.cpp
)
target_include_directories(blobflow_exporters PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(blobflow_exporters PRIVATE
  TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE)
target_link_libraries(blobflow_exporters
  PUBLIC blobflow_core glm::glm OpenVDB::openvdb
  PRIVATE TinyGLTF::TinyGLTF draco::draco TBB::tbb nlohmann_json::nlohmann_json PNG::PNG blobflow_warnings)
