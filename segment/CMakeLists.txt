# segment/: PCA of face and head, GMM segmentation, sequence statistics
# (LAPACK/BLAS), with its report pictures drawn through render/.
gelos_library(segment
  SOURCES data.c pca.c gmm.c labels.c corpus.c report.c pictures.c
  PUBLIC_HEADERS gelos_segment.h
  DEPS gelos::io gelos_render
  PRIVATE_DEPS gelos_dep_lapack Threads::Threads m)
