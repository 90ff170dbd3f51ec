gelos_library(io
  SOURCES c3d.c motive_csv.c wav.c htk_label.c json.c
  PUBLIC_HEADERS gelos_c3d.h gelos_motive.h gelos_wav.h gelos_htk.h gelos_json.h
  DEPS gelos::core)
