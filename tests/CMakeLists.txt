# Unit, property and end-to-end tests. Each GoogleTest case is its own CTest entry, labelled by
# the stage it covers: `ctest -L levelset` runs one stage's tests.
find_package(GTest REQUIRED)
include(GoogleTest)

# Readers that tests use to re-read outputs with the libraries that read them.
add_library(blobflow_test_support STATIC
  support/glb_reader.cpp
  support/usda_parser.cpp
  support/usda_clips.cpp
  support/json_schema.cpp
)
target_include_directories(blobflow_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(blobflow_test_support
  PUBLIC blobflow_exporters
  PRIVATE TinyGLTF::TinyGLTF draco::draco nlohmann_json::nlohmann_json blobflow_warnings)
target_compile_definitions(blobflow_test_support PRIVATE
  TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE)

# blobflow_test(NAME LABEL SOURCES...): one test executable, its cases discovered one by one.
function(blobflow_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE blobflow_pipeline blobflow_test_support
                        GTest::gtest GTest::gtest_main blobflow_warnings)
  target_compile_definitions(${name} PRIVATE
    BLOBFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BLOBFLOW_EXE="$<TARGET_FILE:blobflow>")
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

blobflow_test(nodes_test nodes nodes_test.cpp)
blobflow_test(kinds_test nodes kinds_test.cpp)
blobflow_test(primitives_test nodes primitives_test.cpp)
blobflow_test(warps_test nodes warps_test.cpp)
blobflow_test(blends_test nodes blends_test.cpp)
blobflow_test(track_test nodes track_test.cpp)
blobflow_test(material_test nodes material_test.cpp)
blobflow_test(uv_test nodes uv_test.cpp)
blobflow_test(refinement_test nodes refinement_test.cpp)
blobflow_test(contact_test nodes contact_test.cpp)
blobflow_test(controlled_blend_test nodes controlled_blend_test.cpp)
blobflow_test(bumps_test nodes bumps_test.cpp)
blobflow_test(phyllotaxis_test nodes phyllotaxis_test.cpp)
blobflow_test(creatures_test creatures creatures_test.cpp)
blobflow_test(scene_test scene scene_test.cpp)
blobflow_test(track_reader_test scene track_reader_test.cpp)
blobflow_test(load_limits_test scene load_limits_test.cpp)
add_dependencies(load_limits_test blobflow)
blobflow_test(levelset_test levelset levelset_test.cpp)
blobflow_test(flat_tree_test nodes flat_tree_test.cpp)
blobflow_test(mesh_test mesh mesh_test.cpp)
blobflow_test(subdivide_test subdivide subdivide_test.cpp)
blobflow_test(creature_labels_test mesh creature_labels_test.cpp)
blobflow_test(check_test check check_test.cpp)
blobflow_test(creature_state_test check creature_state_test.cpp)
blobflow_test(vdb_test export vdb_test.cpp)
blobflow_test(ply_test export ply_test.cpp)
blobflow_test(gltf_test export gltf_test.cpp)
blobflow_test(usd_test export usd_test.cpp)
add_dependencies(usd_test blobflow)  # the default scene's stage, through the executable
blobflow_test(preview_test preview preview_test.cpp)
# The web viewer in headless Chromium (tests/viewer/check_viewer.mjs), through the executable.
blobflow_test(viewer_test viewer viewer_test.cpp)
add_dependencies(viewer_test blobflow)
blobflow_test(gltf_validator_test export gltf_validator_test.cpp)
add_dependencies(gltf_validator_test blobflow)
target_compile_definitions(gltf_validator_test PRIVATE
  BLOBFLOW_NODE_MODULES="${PROJECT_BINARY_DIR}/node/node_modules")
blobflow_test(cli_test end_to_end cli_test.cpp)
add_dependencies(cli_test blobflow)
# Optional outputs, check reports, creature state and previews, through the executable.
blobflow_test(outputs_test end_to_end outputs_test.cpp)
add_dependencies(outputs_test blobflow)

# The bad-scene corpus: one CTest entry per tests/bad_scenes/*.json file, run through the
# executable. Adding or changing a file rebuilds the test, so that its cases are discovered again.
blobflow_test(bad_input_test scene bad_input_test.cpp)
add_dependencies(bad_input_test blobflow)
file(GLOB bad_scene_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bad_scenes/*.json)
set_source_files_properties(bad_input_test.cpp PROPERTIES OBJECT_DEPENDS "${bad_scene_files}")

# libFuzzer target for the scene loader (clang only): `cmake --preset sanitize` builds it, scripts/ci_extra.sh runs it.
option(BLOBFLOW_FUZZ "build tests/fuzz/scene_fuzz (libFuzzer; needs clang)" OFF)
if(BLOBFLOW_FUZZ)
  add_subdirectory(fuzz)
endif()

# Robustness at scale (issue 8): memory estimate, interruption and resume.
blobflow_test(memory_estimate_test levelset memory_estimate_test.cpp)
blobflow_test(interrupt_resume_test end_to_end interrupt_resume_test.cpp)
blobflow_test(interrupted_write_test export interrupted_write_test.cpp)
add_dependencies(interrupt_resume_test blobflow)

# Scale-out on a one-node Slurm (issue 8): a job array equals one process (label slurm).
add_subdirectory(slurm)

# Every .vdb blobflow writes opens in OpenVDB's Python binding (Debian's python3-openvdb:
# readAllGridMetadata, then each grid read by name), as pipeline scripts would read them.
add_test(NAME python.PyOpenVdbReadsEveryGridBlobflowWrites
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/pyopenvdb_test.sh
                 $<TARGET_FILE:blobflow> ${PROJECT_SOURCE_DIR})
set_tests_properties(python.PyOpenVdbReadsEveryGridBlobflowWrites PROPERTIES LABELS levelset TIMEOUT 120)
blobflow_test(damaged_cache_test scene damaged_cache_test.cpp)
add_dependencies(damaged_cache_test blobflow)
