# annotate/: head oscillations, full-context labels, HTS corpus export.
add_library(gelos_annotate INTERFACE)
target_link_libraries(gelos_annotate INTERFACE gelos::io)
