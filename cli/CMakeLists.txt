add_executable(gelos_cli main.c cli_util.c cli_guard.c pipeline.c cmd_synth.c cmd_info.c cmd_ingest.c cmd_demo.c cmd_segment.c cmd_clean.c cmd_fill.c
  cmd_annotate.c cmd_review.c cmd_export.c cmd_import.c cmd_blinks.c cmd_train.c cmd_render.c render_take.c
  cmd_generate.c cmd_eval.c cmd_serve.c)
gelos_target_setup(gelos_cli)
set_target_properties(gelos_cli PROPERTIES OUTPUT_NAME gelos)
target_link_libraries(gelos_cli PRIVATE gelos::synth gelos::ingest gelos::io gelos::core
  gelos_corpus gelos_clean gelos_segment gelos_annotate gelos_hmm gelos_render gelos_serve)

# The MPI driver of training, built when an MPI (Debian libopenmpi-dev) is found.
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  add_executable(gelos_train_mpi train_mpi.c)
  gelos_target_setup(gelos_train_mpi)
  set_target_properties(gelos_train_mpi PROPERTIES OUTPUT_NAME gelos-train-mpi)
  target_link_libraries(gelos_train_mpi PRIVATE gelos_hmm MPI::MPI_C)
  install(TARGETS gelos_train_mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  message(STATUS "gelos: MPI found, building gelos-train-mpi")
else()
  message(STATUS "gelos: no MPI (Debian libopenmpi-dev): gelos-train-mpi is not built")
endif()
