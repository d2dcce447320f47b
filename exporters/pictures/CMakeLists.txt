# Pictures: PNG images, SVG plots, movies (through ffmpeg).
add_library(blobflow_pictures STATIC
  png.cpp
  svg_plot.cpp
  movie.cpp
)
blobflow_layer(blobflow_pictures exporters/pictures)
target_link_libraries(blobflow_pictures PRIVATE blobflow_core PNG::PNG blobflow_warnings)
