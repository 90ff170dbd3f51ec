# numeric/: the dense linear algebra the stages share (solves, Cholesky,
# covariance, symmetric eigen-decomposition through LAPACK). Below io and
# the stages, in the gelos-io component, so clean/ (gelos-clean) and the
# stages of libgelos call the same code.
gelos_library(numeric
  SOURCES linalg.c sym_eig.c
  PUBLIC_HEADERS gelos_linalg.h
  DEPS gelos::core
  PRIVATE_DEPS gelos_dep_lapack m ${CMAKE_DL_LIBS})
