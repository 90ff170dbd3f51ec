# hmm/: parameter generation (MLPG) and eye blinks; HSMM training, clustering
# and durations to come.
gelos_library(hmm
  SOURCES mlpg.c blink.c blink_file.c blink_corpus.c hsmm.c train.c train_corpus.c
  PUBLIC_HEADERS gelos_hmm.h gelos_hsmm.h
  DEPS gelos::io
  PRIVATE_DEPS Threads::Threads m)
