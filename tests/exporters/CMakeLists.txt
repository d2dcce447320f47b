# The file formats, re-read by the libraries that read them (label exporters).
blobflow_test(vdb_test export vdb_test.cpp)
blobflow_test(ply_test export ply_test.cpp)
blobflow_test(gltf_test export gltf_test.cpp)
blobflow_cli_test(usd_test export usd_test.cpp)  # the default scene's stage, through the executable
blobflow_cli_test(gltf_validator_test export gltf_validator_test.cpp)
target_compile_definitions(gltf_validator_test PRIVATE
  BLOBFLOW_NODE_MODULES="${PROJECT_BINARY_DIR}/node/node_modules")
blobflow_test(interrupted_write_test export interrupted_write_test.cpp)
