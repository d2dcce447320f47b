# Tools over the pipeline: bench, preview (pictures, sheets, movies), view (the web viewer; its
# page in viewer/), the track table and the check stage's rules and reports (JSON, table, plot).
add_library(blobflow_tools STATIC
  bench.cpp
  bench_pipeline.cpp
  bench_load.cpp
  preview.cpp
  view.cpp
  track_table.cpp
  check_report.cpp
)
blobflow_layer(blobflow_tools pipeline/tools)
target_link_libraries(blobflow_tools
  # bench.h and track_table.h take a Scene, preview.h run's frame ranges and pictures' images,
  # check_report.h the check stage's values.
  PUBLIC blobflow_run blobflow_pictures
  PRIVATE blobflow_formats blobflow_warnings)
# All but preview's ray tracer at -O1, as blobflow_cold (top-level CMakeLists.txt) says.
set_source_files_properties(bench.cpp bench_pipeline.cpp bench_load.cpp view.cpp track_table.cpp
                            check_report.cpp PROPERTIES COMPILE_OPTIONS $<$<CONFIG:Release>:-O1>)

# The web viewer's parts (pipeline/tools/view.h): three.js from build/node (`scripts/setup.sh
# --viewer` or `--test` installs the pinned npm package and esbuild), bundled into one classic
# script, with three's Draco decoder. Built with the executable where the npm packages are there;
# without them `blobflow view` says how to get them.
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
  message(STATUS "no three.js and esbuild in ${viewer_modules}: no web viewer (`scripts/setup.sh --viewer` installs them)")
endif()
target_compile_definitions(blobflow_tools PRIVATE BLOBFLOW_VIEWER_DIR="${BLOBFLOW_VIEWER_DIR}")

