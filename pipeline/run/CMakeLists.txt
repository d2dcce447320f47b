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
blobflow_layer(blobflow_run pipeline/run)
target_link_libraries(blobflow_run
  # stages.h and cache.h take a Scene; stages.h gives the check stage's values (check.h).
  PUBLIC blobflow_config blobflow_stages
  PRIVATE blobflow_formats TBB::tbb blobflow_warnings)
