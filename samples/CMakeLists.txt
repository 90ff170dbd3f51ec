gelos_library(synth
  SOURCES synth.c face_model.c sequence.c artefacts.c audio.c synth_write.c
  PUBLIC_HEADERS gelos_synth.h
  DEPS gelos::io
  PRIVATE_DEPS Threads::Threads m)
