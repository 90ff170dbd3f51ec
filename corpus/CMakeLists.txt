# corpus/: what the stages share below them (DESIGN): the corpus as
# matrices, PCA fitting (numeric/, BLAS for the scores), class runs and label files, the test
# split.
gelos_library(corpus
  SOURCES frames.c pca.c classes.c split.c
  PUBLIC_HEADERS gelos_corpus.h
  DEPS gelos::io gelos::numeric
  PRIVATE_DEPS gelos_dep_lapack m)
