# Unit, property and end-to-end tests, laid out beside the layers they test: nodes/, pipeline/
# (config, stages, run, tools), exporters/, and end_to_end/ (through the executable). Each
# GoogleTest case is its own CTest entry (a program whose cases share a loaded scene runs in a
# few shards instead: blobflow_sharded_test), labelled by its folder and by the stage it covers:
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

# blobflow_test_program(NAME SOURCES...): a test executable, linked with the pipeline, the
# test support and GoogleTest, run in build/tests whatever its folder.
function(blobflow_test_program name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE blobflow_pipeline blobflow_test_support
                        GTest::gtest GTest::gtest_main blobflow_warnings)
  target_compile_definitions(${name} PRIVATE
    BLOBFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BLOBFLOW_EXE="$<TARGET_FILE:blobflow>")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
endfunction()

# blobflow_test_labels(OUT LABEL): a test's labels, LABEL and the name of the folder it is in.
function(blobflow_test_labels out label)
  get_filename_component(folder ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  set(labels ${label} ${folder})
  list(REMOVE_DUPLICATES labels)
  set(${out} ${labels} PARENT_SCOPE)
endfunction()

# blobflow_test(NAME LABEL SOURCES...): one test executable, its cases discovered one by one,
# labelled LABEL and by the folder it is in.
function(blobflow_test name label)
  blobflow_test_program(${name} ${ARGN})
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  # gtest_discover_tests flattens a list of labels into separate arguments, and a directory's
  # LABELS reach no discovered case: a script that CTest reads after the discovered cases gives
  # them both labels.
  blobflow_test_labels(labels ${label})
  set(script ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${script} "if(DEFINED ${name}_TESTS)\n"
                       "  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${labels}\")\n"
                       "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
endfunction()

# blobflow_sharded_test(NAME LABEL SHARDS SOURCES...): one test executable whose cases share a
# costly fixture (the default scene, loaded and simulated once a process: seconds optimized,
# about half a minute under the sanitizers), run as SHARDS CTest entries NAME.K-of-SHARDS, each
# one process running every SHARDS-th case (GoogleTest's sharding). A failing entry's output
# names the case; `NAME --gtest_filter=CASE` runs one alone.
function(blobflow_sharded_test name label shards)
  blobflow_test_program(${name} ${ARGN})
  blobflow_test_labels(labels ${label})
  math(EXPR last "${shards} - 1")
  foreach(index RANGE ${last})
    math(EXPR number "${index} + 1")
    add_test(NAME ${name}.${number}-of-${shards} COMMAND ${name}
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
    set_tests_properties(${name}.${number}-of-${shards} PROPERTIES
      LABELS "${labels}"
      ENVIRONMENT "GTEST_TOTAL_SHARDS=${shards};GTEST_SHARD_INDEX=${index}")
  endforeach()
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

# blobflow_include_test(NAME TARGET SEEN HEADER... HIDDEN HEADER...): compiled with TARGET's
# include roots, the SEEN headers are found and the HIDDEN ones are not (an include of one fails
# to compile with "No such file or directory"): a layer the link line does not allow, a PRIVATE
# link's headers, a header another target keeps to itself (docs/architecture.md).
function(blobflow_include_test name target)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "SEEN;HIDDEN")
  set(source "")
  foreach(header ${arg_SEEN})
    string(APPEND source "#if !__has_include(\"${header}\")\n#error ${header} is not found\n#endif\n")
  endforeach()
  foreach(header ${arg_HIDDEN})
    string(APPEND source "#if __has_include(\"${header}\")\n#error ${header} is found\n#endif\n")
  endforeach()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/include_tests/${name}.cpp "${source}")
  add_test(NAME layers.${name}
           COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only
                   "-I$<JOIN:$<TARGET_PROPERTY:${target},INCLUDE_DIRECTORIES>,;-I>"
                   ${CMAKE_CURRENT_BINARY_DIR}/include_tests/${name}.cpp
           COMMAND_EXPAND_LISTS)
  set_tests_properties(layers.${name} PROPERTIES LABELS layers TIMEOUT 30)
endfunction()

blobflow_include_test(StagesSeeNeitherTheConfigNorThePictures blobflow_stages
  SEEN pipeline/stages/check.h nodes/core/node.h core/mesh.h
  HIDDEN pipeline/config/scene.h exporters/pictures/svg_plot.h pipeline/tools/check_report.h)
blobflow_include_test(RunSeesNotTheStagesOwnHeaders blobflow_run
  SEEN pipeline/run/shot_exporter.h pipeline/stages/levelset.h exporters/formats/gltf.h
  HIDDEN pipeline/stages/levelset_distance.h pipeline/stages/attribute_grid.h)
blobflow_include_test(CommandLineSeesNotRunsOwnHeadersNorTheFormats blobflow
  SEEN pipeline/run/stages.h pipeline/tools/check_report.h
  HIDDEN pipeline/run/shot_exporter.h pipeline/run/frame_stream.h exporters/formats/gltf.h)
blobflow_include_test(FormatsSeeNoNode blobflow_formats
  SEEN exporters/formats/vdb.h core/mesh.h
  HIDDEN nodes/core/node.h exporters/pictures/png.h)

# libFuzzer target for the scene loader (clang only): `cmake --preset sanitize` builds it, scripts/ci_extra.sh runs it.
option(BLOBFLOW_FUZZ "build tests/fuzz/scene_fuzz (libFuzzer; needs clang)" OFF)
if(BLOBFLOW_FUZZ)
  add_subdirectory(fuzz)
endif()
