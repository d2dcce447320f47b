# Unit, property and end-to-end tests, laid out beside the layers they test: nodes/, pipeline/
# (config, stages, run, tools), exporters/, and end_to_end/ (through the executable). Each
# GoogleTest case is its own CTest entry, labelled by its folder and by the stage it covers:
# `ctest -L levelset` runs one stage's tests, `ctest -L exporters` one folder's.
include(GoogleTest)

# Readers that tests use to re-read outputs with the libraries that read them.
add_library(blobflow_test_support STATIC
  support/glb_reader.cpp
  support/usda_parser.cpp
  support/usda_clips.cpp
  support/json_schema.cpp
  support/node_makers.cpp
)
blobflow_layer(blobflow_test_support tests/support)
target_link_libraries(blobflow_test_support
  PUBLIC blobflow_pipeline  # the header-only helpers use core's readFile and nodes' Node
  PRIVATE TinyGLTF::TinyGLTF draco::draco nlohmann_json::nlohmann_json blobflow_warnings)
target_compile_definitions(blobflow_test_support PRIVATE
  TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE)

# blobflow_test(NAME LABEL SOURCES...): one test executable, its cases discovered one by one,
# labelled LABEL and by the folder it is in. They run in build/tests whatever their folder.
function(blobflow_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE blobflow_pipeline blobflow_test_support
                        GTest::gtest GTest::gtest_main blobflow_warnings)
  target_compile_definitions(${name} PRIVATE
    BLOBFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BLOBFLOW_EXE="$<TARGET_FILE:blobflow>")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  # gtest_discover_tests flattens a list of labels into separate arguments, and a directory's
  # LABELS reach no discovered case: a script that CTest reads after the discovered cases gives
  # them both labels.
  get_filename_component(folder ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  set(labels ${label} ${folder})
  list(REMOVE_DUPLICATES labels)
  set(script ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${script} "if(DEFINED ${name}_TESTS)\n"
                       "  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${labels}\")\n"
                       "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
endfunction()

# blobflow_cli_test(NAME LABEL SOURCES...): a test that runs the executable, built after it.
function(blobflow_cli_test name label)
  blobflow_test(${name} ${label} ${ARGN})
  add_dependencies(${name} blobflow)
endfunction()

add_subdirectory(nodes)
add_subdirectory(pipeline)
add_subdirectory(exporters)
add_subdirectory(end_to_end)

# libFuzzer target for the scene loader (clang only): `cmake --preset sanitize` builds it, scripts/ci_extra.sh runs it.
option(BLOBFLOW_FUZZ "build tests/fuzz/scene_fuzz (libFuzzer; needs clang)" OFF)
if(BLOBFLOW_FUZZ)
  add_subdirectory(fuzz)
endif()
