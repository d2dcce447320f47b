# Output files, which see meshes and grids only, never config or nodes: the file formats
# (formats/) and the pictures (pictures/).
add_subdirectory(formats)
add_subdirectory(pictures)
