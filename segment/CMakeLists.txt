# segment/: PCA of face and head, GMM segmentation, sequence statistics
# (LAPACK/BLAS); its report pictures are figures (core/gelos_figure.h)
# handed to the caller, who draws them (render/).
gelos_library(segment
  SOURCES gmm.c labels.c corpus.c report.c pictures.c
  PUBLIC_HEADERS gelos_segment.h
  DEPS gelos::corpus gelos::numeric
  PRIVATE_DEPS gelos_dep_lapack Threads::Threads m)
# The EM loops of gmm.c vectorise only when comparisons may be evaluated
# for both sides of a select; gelos never reads the floating-point
# exception flags, so nothing observable changes.
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(gmm.c PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
endif()
