# The executable: the command line, the one place that chooses exit codes. One file per group of
# subcommands (commands.h).
add_executable(blobflow
  cli.cpp
  stage_commands.cpp
  tool_commands.cpp
  nodes_command.cpp
  version.cpp
)
target_link_libraries(blobflow PRIVATE blobflow_tools blobflow_run blobflow_config
                      blobflow_operators blobflow_tracks blobflow_core CLI11::CLI11
                      blobflow_warnings blobflow_cold)
set_target_properties(blobflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
blobflow_layer(blobflow pipeline/cli PRIVATE_HEADERS commands.h)
# The web viewer's parts, where they can be made (pipeline/tools/CMakeLists.txt), come with it.
if(TARGET blobflow_viewer)
  add_dependencies(blobflow blobflow_viewer)
endif()

# `blobflow --version`: the project's version, the commit (remade at every build, rewritten only
# when it changes: cmake/git_commit.cmake) and the versions of the libraries (version.cpp).
find_package(Git QUIET)
set(BLOBFLOW_COMMIT_DIR ${CMAKE_CURRENT_BINARY_DIR}/commit CACHE INTERNAL
    "the folder of blobflow_commit.h (also read by the test of --version)")
add_custom_target(blobflow_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} "-DGIT=${GIT_EXECUTABLE}"
          -DOUT=${BLOBFLOW_COMMIT_DIR}/blobflow_commit.h -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${BLOBFLOW_COMMIT_DIR}/blobflow_commit.h
  VERBATIM)
add_dependencies(blobflow blobflow_commit)
target_include_directories(blobflow PRIVATE ${BLOBFLOW_COMMIT_DIR})
target_include_directories(blobflow SYSTEM PRIVATE ${OSD_INCLUDE_DIR})
target_link_libraries(blobflow PRIVATE draco::draco glm::glm OpenVDB::openvdb TBB::tbb
                      nlohmann_json::nlohmann_json)
target_compile_definitions(blobflow PRIVATE BLOBFLOW_VERSION="${PROJECT_VERSION}"
                           BLOBFLOW_TINYGLTF_VERSION="${TinyGLTF_VERSION}")
