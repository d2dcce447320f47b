# The node interface every layer of nodes/ shares: geometry, the kind table, Node and its
# materials, the registry's parameter and type tables.
add_library(blobflow_nodes_core STATIC
  material.cpp
  node_registry.cpp
)
blobflow_layer(blobflow_nodes_core nodes/core)
target_link_libraries(blobflow_nodes_core
  PUBLIC glm::glm  # geometry.h's vectors and matrices
         blobflow_core  # node_registry.h's parameters are core/field.h's Fields
  PRIVATE blobflow_warnings)
