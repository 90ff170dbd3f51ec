# segment/: PCA of face and head, GMM segmentation, sequence statistics
# (LAPACK/BLAS), with its report pictures drawn through render/.
gelos_library(segment
  SOURCES data.c pca.c gmm.c labels.c corpus.c report.c pictures.c
  PUBLIC_HEADERS gelos_segment.h
  DEPS gelos::io gelos_render
  PRIVATE_DEPS gelos_dep_lapack Threads::Threads m ${CMAKE_DL_LIBS})
# The EM loops of gmm.c vectorise only when comparisons may be evaluated
# for both sides of a select; gelos never reads the floating-point
# exception flags, so nothing observable changes.
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(gmm.c PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
endif()
