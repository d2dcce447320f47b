# Field functions and the primitives (leaves of the BlobTree).
add_library(blobflow_fields STATIC
  field_function.cpp
  primitives.cpp
)
blobflow_layer(blobflow_fields nodes/fields)
target_link_libraries(blobflow_fields
  PUBLIC blobflow_nodes_core  # primitives are Nodes
  PRIVATE blobflow_core blobflow_warnings)
