# Scene loading, posing, the stages, frame scheduling and the command line.
add_library(blobflow_pipeline STATIC
  track_reader.cpp
  track_table.cpp
  scene.cpp
  creature_scene.cpp
  load_limits.cpp
  preview.cpp
  view.cpp
  roughness.cpp
  creature_labels.cpp
  frames.cpp
  levelset.cpp
  levelset_distance.cpp
  mesh.cpp
  subdivide.cpp
  check.cpp
  cache.cpp
  stages.cpp
  bench.cpp
  bench_pipeline.cpp
  bench_load.cpp
  progress.cpp
  memory_estimate.cpp
  interrupt.cpp
  resume.cpp
  verify.cpp
)
target_include_directories(blobflow_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(blobflow_pipeline SYSTEM PRIVATE ${OSD_INCLUDE_DIR})
target_link_libraries(blobflow_pipeline
  PUBLIC blobflow_core blobflow_nodes blobflow_exporters OpenVDB::openvdb TBB::tbb nlohmann_json::nlohmann_json
  PRIVATE ${OSD_CPU_LIBRARY} blobflow_warnings)

# The web viewer's parts (pipeline/view.h): three.js from build/node (scripts/setup.sh installs the
# pinned npm package and esbuild), bundled into one classic script, with three's Draco decoder.
set(BLOBFLOW_VIEWER_DIR ${PROJECT_BINARY_DIR}/viewer)
set(viewer_modules ${PROJECT_BINARY_DIR}/node/node_modules)
if(NOT EXISTS ${viewer_modules}/three/package.json)  # another build folder (sanitize): setup.sh's
  set(viewer_modules ${PROJECT_SOURCE_DIR}/build/node/node_modules)
endif()
set(viewer_draco ${viewer_modules}/three/examples/jsm/libs/draco/gltf)
if(EXISTS ${viewer_modules}/.bin/esbuild AND EXISTS ${viewer_modules}/three/package.json)
  add_custom_command(OUTPUT ${BLOBFLOW_VIEWER_DIR}/viewer.js
    COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${viewer_modules} ${viewer_modules}/.bin/esbuild
            ${CMAKE_CURRENT_SOURCE_DIR}/viewer/main.js --bundle --format=iife --minify
            # DRACOLoader makes its default decoder URLs from import.meta.url, which a classic
            # script has not: any base does, the page hands the decoder over itself (main.js).
            "--define:import.meta.url=\"file:///blobflow-viewer/\""
            --legal-comments=eof --log-level=warning --outfile=${BLOBFLOW_VIEWER_DIR}/viewer.js
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/viewer/index.html
            ${viewer_draco}/draco_wasm_wrapper.js ${viewer_draco}/draco_decoder.wasm ${BLOBFLOW_VIEWER_DIR}
    DEPENDS viewer/main.js viewer/index.html ${viewer_modules}/three/package.json
    VERBATIM)
  add_custom_target(blobflow_viewer ALL DEPENDS ${BLOBFLOW_VIEWER_DIR}/viewer.js)
else()
  message(WARNING "no three.js and esbuild in ${viewer_modules}: `blobflow view` will not work (run scripts/setup.sh)")
endif()
target_compile_definitions(blobflow_pipeline PRIVATE BLOBFLOW_VIEWER_DIR="${BLOBFLOW_VIEWER_DIR}")

add_executable(blobflow cli.cpp)
target_link_libraries(blobflow PRIVATE blobflow_pipeline CLI11::CLI11 blobflow_warnings)
set_target_properties(blobflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
