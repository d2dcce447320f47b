# Nodes with children: CSG operators, blends, transforms, warps, contact, bumps, refinement
# hierarchies; and the registry of every built-in node type (builtin_nodes.h).
add_library(blobflow_operators STATIC
  operators.cpp
  blends.cpp
  transform.cpp
  warps.cpp
  contact.cpp
  bumps.cpp
  refinement.cpp
  builtin_nodes.cpp
)
blobflow_layer(blobflow_operators nodes/operators)
target_link_libraries(blobflow_operators
  PUBLIC blobflow_nodes_core  # operators are Nodes; builtin_nodes.h gives a NodeRegistry
  PRIVATE blobflow_fields blobflow_core blobflow_warnings)  # bumps' field functions, primitives
