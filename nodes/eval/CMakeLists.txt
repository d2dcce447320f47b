# Evaluating a posed tree fast: the flat evaluator (a pruned post-order program over the leaves).
add_library(blobflow_eval STATIC
  correspondence.cpp
  flat_material.cpp
  flat_tree.cpp
)
blobflow_layer(blobflow_eval nodes/eval)
target_link_libraries(blobflow_eval
  PUBLIC blobflow_nodes_core  # it compiles a Node
  PRIVATE blobflow_operators blobflow_warnings)  # the operators' parameters and formulas
