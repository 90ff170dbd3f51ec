# annotate/: head oscillations, full-context labels, HTS corpus export,
# review pictures (through render/) and the TextGrid / EAF round trip.
gelos_library(annotate
  SOURCES units.c corpus.c export.c import.c review.c
  PUBLIC_HEADERS gelos_annotate.h
  DEPS gelos::io gelos_segment gelos_render
  PRIVATE_DEPS m)
