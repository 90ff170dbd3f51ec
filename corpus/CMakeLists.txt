# corpus/: what the stages share below them (DESIGN): the corpus as
# matrices, PCA fitting (LAPACK/BLAS), class runs and label files, the test
# split.
gelos_library(corpus
  SOURCES frames.c pca.c classes.c split.c
  PUBLIC_HEADERS gelos_corpus.h
  DEPS gelos::io
  PRIVATE_DEPS gelos_dep_lapack m ${CMAKE_DL_LIBS})
