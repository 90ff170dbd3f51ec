# hmm/: parameter generation (MLPG) and eye blinks; HSMM training, clustering
# and durations to come.
gelos_library(hmm
  SOURCES mlpg.c blink.c
  PUBLIC_HEADERS gelos_hmm.h
  DEPS gelos::core
  PRIVATE_DEPS m)
