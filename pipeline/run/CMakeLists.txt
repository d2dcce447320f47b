# Running the stages over frames: frame selection, the cache folder and its records, resume,
# verify, interruption, progress, the memory estimate, and each stage run over the cache.
add_library(blobflow_run STATIC
  frames.cpp
  scene_parts.cpp
  cache.cpp
  resume.cpp
  verify.cpp
  interrupt.cpp
  progress.cpp
  memory_estimate.cpp
  frame_steps.cpp
  shot_exporter.cpp
  stages.cpp
  run.cpp
)
# shot_exporter.h and frame_stream.h are this library's own, seen by no other target
# (shot_exporter.h includes the formats' headers, which blobflow_run links privately).
blobflow_layer(blobflow_run pipeline/run PRIVATE_HEADERS shot_exporter.h frame_stream.h)
target_link_libraries(blobflow_run
  # stages.h and cache.h take a Scene; stages.h gives the check stage's values (check.h).
  PUBLIC blobflow_config blobflow_stages
  PRIVATE blobflow_formats TBB::tbb blobflow_warnings)
