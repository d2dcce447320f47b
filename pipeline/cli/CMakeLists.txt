# The executable: the command line, the one place that chooses exit codes.
add_executable(blobflow cli.cpp)
target_link_libraries(blobflow PRIVATE blobflow_tools blobflow_run blobflow_config blobflow_nodes
                      blobflow_core CLI11::CLI11 blobflow_warnings)
set_target_properties(blobflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
