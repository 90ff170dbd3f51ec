# hmm/: HSMM training (forward-backward over explicit durations, MDL
# clustering, the HTS recipe), parameter generation (MLPG) and eye blinks.
gelos_library(hmm
  SOURCES mlpg.c blink.c blink_file.c blink_figure.c blink_corpus.c hsmm.c cluster.c train.c train_corpus.c generate.c laugh.c eval.c
  PUBLIC_HEADERS gelos_hmm.h gelos_hsmm.h gelos_generate.h gelos_laugh.h gelos_eval.h
  DEPS gelos::io gelos::numeric
  PRIVATE_DEPS Threads::Threads m)
