# The executable run as a user runs it (label end_to_end).
blobflow_cli_test(cli_test end_to_end cli_test.cpp)
# `--version` against the headers, the commit the build found and tinygltf's CMake package.
target_include_directories(cli_test PRIVATE ${BLOBFLOW_COMMIT_DIR})
target_include_directories(cli_test SYSTEM PRIVATE ${OSD_INCLUDE_DIR})
target_compile_definitions(cli_test PRIVATE BLOBFLOW_VERSION="${PROJECT_VERSION}"
                           BLOBFLOW_TINYGLTF_VERSION="${TinyGLTF_VERSION}")
# Optional outputs, check reports, creature state and previews, through the executable.
blobflow_cli_test(outputs_test end_to_end outputs_test.cpp)
# The web viewer in headless Chromium (tests/end_to_end/viewer/check_viewer.mjs), through the executable.
blobflow_cli_test(viewer_test viewer viewer_test.cpp)

# The USD stage opened and flattened by real OpenUSD (tests/tools/usd_flatten.mjs, npm's
# three-usdz-loader), value clips composed, then read back.
blobflow_cli_test(openusd_test export openusd_test.cpp)
target_compile_definitions(openusd_test PRIVATE
  BLOBFLOW_NODE_MODULES="${PROJECT_BINARY_DIR}/node/node_modules")

# The bad-scene corpus: one CTest entry per tests/bad_scenes/*.json file, run through the
# executable. Adding or changing a file rebuilds the test, so that its cases are discovered again.
blobflow_cli_test(bad_input_test scene bad_input_test.cpp)
file(GLOB bad_scene_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/bad_scenes/*.json)
set_source_files_properties(bad_input_test.cpp PROPERTIES OBJECT_DEPENDS "${bad_scene_files}")
blobflow_cli_test(damaged_cache_test scene damaged_cache_test.cpp)

# Robustness at scale: interruption and resume.
blobflow_cli_test(interrupt_resume_test end_to_end interrupt_resume_test.cpp)
# An edited scene run again into its folder: what the edit leaves is kept, the rest made again,
# and the folder equals a fresh run's.
blobflow_cli_test(edit_resume_test end_to_end edit_resume_test.cpp)

# Scale-out on a one-node Slurm: a job array equals one process (label slurm).
add_subdirectory(slurm)

# Every .vdb blobflow writes opens in OpenVDB's Python binding (Debian's python3-openvdb:
# readAllGridMetadata, then each grid read by name), as pipeline scripts would read them.
add_test(NAME python.PyOpenVdbReadsEveryGridBlobflowWrites
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/pyopenvdb_test.sh
                 $<TARGET_FILE:blobflow> ${PROJECT_SOURCE_DIR}
         WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
set_tests_properties(python.PyOpenVdbReadsEveryGridBlobflowWrites PROPERTIES LABELS "levelset;end_to_end" TIMEOUT 120)

# The .glb's materials as Blender's glTF importer reads them (Debian's blender, installed by
# `scripts/setup.sh --test`): one a part, the anemone's translucent.
add_test(NAME blender.ImportsAMaterialAPartTheAnemonesTranslucent
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender/blender_test.sh
                 $<TARGET_FILE:blobflow> ${PROJECT_SOURCE_DIR}
         WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
set_tests_properties(blender.ImportsAMaterialAPartTheAnemonesTranslucent PROPERTIES
                     LABELS "export;end_to_end" TIMEOUT 180)

# The node, track and creature-section tables of docs/scene-format.md are those the executable
# lists (`blobflow nodes`): a new field or kind fails here until the tables are regenerated.
add_test(NAME docs.SceneFormatTablesEqualTheExecutablesListing
         COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/node_tables.py $<TARGET_FILE:blobflow>
                 --check ${PROJECT_SOURCE_DIR}/docs/scene-format.md)
set_tests_properties(docs.SceneFormatTablesEqualTheExecutablesListing PROPERTIES
                     LABELS "end_to_end" TIMEOUT 60)
