gelos_library(ingest
  SOURCES ingest.c
  PUBLIC_HEADERS gelos_ingest.h
  DEPS gelos::io
  PRIVATE_DEPS gelos_dep_lapack)
