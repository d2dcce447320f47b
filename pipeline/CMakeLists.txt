# Scene loading (config/), the stages (stages/), running them over frames (run/), the tools
# (tools/: bench, preview, view, track table) and the command line (cli/); one target each,
# layered config, stages < run < tools < cli (docs/architecture.md).
add_subdirectory(config)
add_subdirectory(stages)
add_subdirectory(run)
add_subdirectory(tools)
add_subdirectory(cli)

# Every layer at once, for the tests and the fuzzers, which reach into all of them.
add_library(blobflow_pipeline INTERFACE)
target_link_libraries(blobflow_pipeline INTERFACE
  blobflow_tools blobflow_run blobflow_stages blobflow_config blobflow_formats blobflow_pictures
  blobflow_creatures blobflow_eval blobflow_tracks blobflow_operators blobflow_fields
  blobflow_nodes_core blobflow_core OpenVDB::openvdb TBB::tbb nlohmann_json::nlohmann_json)
