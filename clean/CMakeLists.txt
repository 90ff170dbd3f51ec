# clean/: gap filling (Ceres behind one C++ adapter, FLANN donor frames),
# spikes, swaps, neutral face, head normalisation.
gelos_library(clean
  SOURCES fill.c spline.c model.c donor.c artefacts.c take.c corpus.c ceres_adapter.cc
  PUBLIC_HEADERS gelos_clean.h
  DEPS gelos::io gelos::numeric
  PRIVATE_DEPS Ceres::ceres gelos_dep_flann Threads::Threads m)
