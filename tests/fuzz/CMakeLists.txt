# libFuzzer targets for the scene loader and the cache readers (clang only): configure with the `fuzz` preset, which
# instruments the libraries with -fsanitize=fuzzer-no-link; this target links libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "BLOBFLOW_FUZZ needs clang (libFuzzer); the compiler is ${CMAKE_CXX_COMPILER_ID}: "
                      "configure with `cmake --preset sanitize` or -DCMAKE_CXX_COMPILER=clang++")
endif()
add_executable(scene_fuzz scene_fuzz.cpp)
target_link_libraries(scene_fuzz PRIVATE blobflow_pipeline blobflow_warnings)
target_compile_options(scene_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(scene_fuzz PRIVATE -fsanitize=fuzzer)

# The cache readers: the .vdb structure check, the mesh caches, the sidecars, the
# manifest and the frame records, one target (the first byte of an input picks the reader).
add_executable(cache_fuzz cache_fuzz.cpp)
target_link_libraries(cache_fuzz PRIVATE blobflow_pipeline blobflow_warnings)
target_compile_options(cache_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(cache_fuzz PRIVATE -fsanitize=fuzzer)
