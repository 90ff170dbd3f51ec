# hmm/: parameter generation (MLPG) now; HSMM training, clustering,
# durations and blinks to come.
gelos_library(hmm
  SOURCES mlpg.c
  PUBLIC_HEADERS gelos_hmm.h
  DEPS gelos::core
  PRIVATE_DEPS m)
