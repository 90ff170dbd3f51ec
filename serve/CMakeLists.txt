# serve/: the Modbus TCP server for live generation (libmodbus), and its
# frame sources: the take replayer (a corpus's takes) and the generator
# (laughs made from the corpus's trained models).
gelos_library(serve
  SOURCES serve.c take_source.c gen_source.c
  PUBLIC_HEADERS gelos_serve.h
  DEPS gelos::io gelos::hmm
  PRIVATE_DEPS PkgConfig::MODBUS Threads::Threads m)
