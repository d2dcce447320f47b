# The stages, named by what they make: level set (and its creature labels, roughness), mesh,
# subdivision, check. Functions of values (posed nodes, grids, meshes); they never see the config.
add_library(blobflow_stages STATIC
  levelset.cpp
  levelset_distance.cpp
  motion.cpp
  shell_attributes.cpp
  roughness.cpp
  creature_labels.cpp
  mesh.cpp
  subdivide.cpp
  check.cpp
  anemone_figures.cpp
)
# levelset_distance.h and attribute_grid.h are this library's own, seen by no other target.
blobflow_layer(blobflow_stages pipeline/stages PRIVATE_HEADERS levelset_distance.h attribute_grid.h)
target_include_directories(blobflow_stages SYSTEM PRIVATE ${OSD_INCLUDE_DIR})
target_link_libraries(blobflow_stages
  # The stages take posed nodes and give OpenVDB grids and core's Mesh.
  PUBLIC blobflow_nodes_core blobflow_core OpenVDB::openvdb
  PRIVATE blobflow_eval ${OSD_CPU_LIBRARY} TBB::tbb blobflow_warnings)
