# Scale-out on a real scheduler: a one-node Slurm on the loopback runs the default scene
# as a four-task job array through scripts/slurm/submit.sh; the gathered result must equal a
# single-process run. Skipped (not failed) where the Slurm daemons cannot run: no root, or the
# packages missing (`scripts/setup.sh --test` installs them). `ctest -L slurm` runs it alone.
add_executable(vdb_equal vdb_equal.cpp)
target_link_libraries(vdb_equal PRIVATE OpenVDB::openvdb blobflow_warnings)
# The tests' VDB comparison is header-only and needs OpenVDB alone: its include root, not its library.
target_include_directories(vdb_equal PRIVATE ${PROJECT_BINARY_DIR}/layers/blobflow_test_support)

add_test(NAME slurm.JobArrayEqualsOneProcess
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/job_array_test.sh
                 $<TARGET_FILE:blobflow> $<TARGET_FILE:vdb_equal> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm.JobArrayEqualsOneProcess PROPERTIES
  LABELS "slurm;end_to_end" SKIP_RETURN_CODE 77 TIMEOUT 420)  # above the script's own 240 s limit
