# clean/: gap filling (Ceres behind one C++ adapter, FLANN donor frames),
# spikes, swaps, neutral face, head normalisation. Its dependencies are
# checked at configure time so a build machine is complete from the start.
add_library(gelos_clean INTERFACE)
target_link_libraries(gelos_clean INTERFACE gelos::io Ceres::ceres gelos_dep_flann)
