cmake_minimum_required(VERSION 3.22)
project(blobflow VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Debian 12 ships FindOpenVDB.cmake outside CMake's default module path.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB /usr/lib/cmake/OpenVDB)

find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(draco REQUIRED)
find_package(PNG REQUIRED)  # libpng-dev: preview pictures
# libxxhash-dev: the content hashes of the frame records (core/atomic_file.h). No CMake config.
find_library(XXHASH_LIBRARY NAMES xxhash REQUIRED)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
# OpenSubdiv's CMake config names a static library the Debian package does not ship: find the
# shared CPU library and the headers directly.
find_library(OSD_CPU_LIBRARY NAMES osdCPU REQUIRED)
find_path(OSD_INCLUDE_DIR opensubdiv/far/topologyRefiner.h REQUIRED)

# Warnings for the project's own code only.
add_library(blobflow_warnings INTERFACE)
target_compile_options(blobflow_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)
option(BLOBFLOW_WERROR "the project's warnings are errors (CI: .ci/run)" OFF)
if(BLOBFLOW_WERROR)
  target_compile_options(blobflow_warnings INTERFACE -Werror)
endif()

# The code whose speed does not matter (the command line, the scene readers, the tools but
# preview's ray tracer) is compiled at -O1 in Release builds: it compiles in about two thirds of
# the time, and the stages, the nodes and the writers keep -O3. Linked (or set on files) PRIVATE.
add_library(blobflow_cold INTERFACE)
target_compile_options(blobflow_cold INTERFACE $<$<CONFIG:Release>:-O1>)

# blobflow_layer(TARGET FOLDER [PRIVATE_HEADERS NAME.h...]): TARGET's headers, included as
# "FOLDER/name.h", are found only by TARGET and the targets that link it (PUBLIC links pass them
# on, PRIVATE ones do not): each target's include root holds a link to each header of its own
# folder alone, so that an include the link line does not allow (a stage including the config
# reader) fails to compile. The PRIVATE_HEADERS, those TARGET keeps to itself, are linked into a
# second root that only TARGET sees. docs/architecture.md.
function(blobflow_layer target folder)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "PRIVATE_HEADERS")
  set(public ${PROJECT_BINARY_DIR}/layers/${target}/${folder})
  set(private ${PROJECT_BINARY_DIR}/layers/private/${target}/${folder})
  # A build folder made before the headers were linked one by one holds a link to the folder.
  if(IS_SYMLINK ${public})
    file(REMOVE ${public})
  endif()
  foreach(dir ${public} ${private})
    file(GLOB old_links ${dir}/*.h)
    foreach(link ${old_links})  # links to headers since moved or made private
      if(IS_SYMLINK ${link})
        file(REMOVE ${link})
      endif()
    endforeach()
    file(MAKE_DIRECTORY ${dir})
  endforeach()
  file(GLOB headers RELATIVE ${PROJECT_SOURCE_DIR}/${folder} CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/${folder}/*.h)
  foreach(header ${headers})
    set(root ${public})
    if(header IN_LIST arg_PRIVATE_HEADERS)
      set(root ${private})
    endif()
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder}/${header} ${root}/${header} SYMBOLIC)
  endforeach()
  foreach(header ${arg_PRIVATE_HEADERS})
    if(NOT header IN_LIST headers)
      message(FATAL_ERROR "blobflow_layer(${target}): no private header ${folder}/${header}")
    endif()
  endforeach()
  target_include_directories(${target} PUBLIC ${PROJECT_BINARY_DIR}/layers/${target})
  if(arg_PRIVATE_HEADERS)
    target_include_directories(${target} PRIVATE ${PROJECT_BINARY_DIR}/layers/private/${target})
  endif()
endfunction()

add_subdirectory(core)
add_subdirectory(nodes)
add_subdirectory(exporters)
add_subdirectory(pipeline)

# The tests need GoogleTest (Debian's libgtest-dev), which building and running blobflow does not.
# BLOBFLOW_TESTS: ON builds them all and fails without GoogleTest (`scripts/setup.sh --test`,
# CI); AUTO builds them where GoogleTest is installed; OFF builds none.
include(CTest)
set(BLOBFLOW_TESTS AUTO CACHE STRING "build the tests: ON (GoogleTest required), AUTO or OFF")
set_property(CACHE BLOBFLOW_TESTS PROPERTY STRINGS ON AUTO OFF)
if(BUILD_TESTING AND NOT BLOBFLOW_TESTS STREQUAL "OFF")
  if(BLOBFLOW_TESTS STREQUAL "ON")
    find_package(GTest REQUIRED)
  else()
    find_package(GTest QUIET)
  endif()
  if(GTest_FOUND)
    add_subdirectory(tests)
  else()
    message(STATUS "GoogleTest not found: no tests (`scripts/setup.sh --test` installs it and runs them)")
  endif()
endif()
