# The BlobTree and what animates it, one target per layer (docs/architecture.md): core (the Node
# interface, the kind table, materials, the registry's types) < fields (field functions and
# primitives) < operators (nodes with children, and the registry of every built-in type) <
# eval (the flat evaluator) and creatures (anemone, starfish, the escape response), which also
# see tracks (tracks and the node templates they animate, over core).
add_subdirectory(core)
add_subdirectory(fields)
add_subdirectory(operators)
add_subdirectory(tracks)
add_subdirectory(creatures)
add_subdirectory(eval)
