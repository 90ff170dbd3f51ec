# hmm/: HSMM training, clustering, durations, MLPG, blinks.
add_library(gelos_hmm INTERFACE)
target_link_libraries(gelos_hmm INTERFACE gelos::io)
