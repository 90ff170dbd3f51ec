# serve/: the Modbus TCP server for live generation (libmodbus), and the
# take replayer, a frame source that plays a corpus's takes.
gelos_library(serve
  SOURCES serve.c take_source.c
  PUBLIC_HEADERS gelos_serve.h
  DEPS gelos::io
  PRIVATE_DEPS PkgConfig::MODBUS Threads::Threads m)
