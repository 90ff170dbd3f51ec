gelos_library(core
  SOURCES status.c diag.c alloc.c src.c afile.c lock.c cleanup.c take.c rotation.c text.c
          numparse.c clocale.c figure.c
  PUBLIC_HEADERS gelos_core.h gelos_guard.h gelos_take.h gelos_text.h gelos_numeric.h
                 gelos_numparse.h gelos_figure.h
  DEPS m
  PRIVATE_DEPS Threads::Threads)
