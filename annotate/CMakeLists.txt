# annotate/: head oscillations, full-context labels, HTS corpus export,
# review pictures (figures the caller draws through render/) and the
# TextGrid / EAF round trip.
gelos_library(annotate
  SOURCES units.c corpus.c export.c import.c meta.c review.c inputs.c
  PUBLIC_HEADERS gelos_annotate.h
  DEPS gelos::corpus
  PRIVATE_DEPS m)
