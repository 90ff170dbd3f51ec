# segment/: PCA and GMM segmentation (LAPACK/BLAS).
add_library(gelos_segment INTERFACE)
target_link_libraries(gelos_segment INTERFACE gelos::io gelos_dep_lapack)
