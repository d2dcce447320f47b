# Writes OUT, a header that defines BLOBFLOW_GIT_COMMIT: the commit of the source tree SOURCE_DIR
# (12 hex digits), or "unknown" where the tree is not a git checkout of its own or GIT (the git
# executable) is not there. The file is rewritten only when that changes, so that an unchanged
# commit rebuilds nothing. Run at every build: cmake -DSOURCE_DIR=... -DGIT=... -DOUT=... -P
set(commit unknown)
if(GIT)
  execute_process(COMMAND ${GIT} -C ${SOURCE_DIR} rev-parse --show-toplevel --short=12 HEAD
                  OUTPUT_VARIABLE lines OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE status ERROR_QUIET)
  if(status EQUAL 0)
    string(REPLACE "\n" ";" lines "${lines}")
    list(LENGTH lines count)
    if(count EQUAL 2)
      list(GET lines 0 top)
      list(GET lines 1 head)
      get_filename_component(top "${top}" REALPATH)
      get_filename_component(source "${SOURCE_DIR}" REALPATH)
      # A tree inside another project's checkout is not that project's commit.
      if(top STREQUAL source AND head MATCHES "^[0-9a-f]+$")
        set(commit ${head})
      endif()
    endif()
  endif()
endif()
file(CONFIGURE OUTPUT ${OUT}
     CONTENT "// Made by cmake/git_commit.cmake at build time.\n#define BLOBFLOW_GIT_COMMIT \"${commit}\"\n")
