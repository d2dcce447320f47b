# The executable: the command line, the one place that chooses exit codes. One file per group of
# subcommands (commands.h).
add_executable(blobflow
  cli.cpp
  stage_commands.cpp
  tool_commands.cpp
  nodes_command.cpp
)
target_link_libraries(blobflow PRIVATE blobflow_tools blobflow_run blobflow_config
                      blobflow_operators blobflow_tracks blobflow_core CLI11::CLI11
                      blobflow_warnings)
set_target_properties(blobflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
blobflow_layer(blobflow pipeline/cli)
