# hmm/: parameter generation (MLPG), eye blinks and decision-tree clustering;
# HSMM training and durations to come.
gelos_library(hmm
  SOURCES mlpg.c blink.c blink_file.c blink_corpus.c cluster.c
  PUBLIC_HEADERS gelos_hmm.h gelos_hsmm.h
  DEPS gelos::io
  PRIVATE_DEPS m)
