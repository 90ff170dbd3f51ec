# Benchmarks run on demand, never as part of the test suite:
#   cmake --build BUILD --target bench_synth
add_custom_target(bench_synth
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_synth.sh $<TARGET_FILE:gelos_cli>
  DEPENDS gelos_cli
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  USES_TERMINAL)

add_executable(bench_io bench_io.c)
gelos_target_setup(bench_io)
target_link_libraries(bench_io PRIVATE gelos::io)
# The Motive reader from memory, least of REPS per file: bench_csv_mem [--no-wide] DIR|FILE [REPS].
add_executable(bench_csv_mem bench_csv_mem.c)
gelos_target_setup(bench_csv_mem)
target_link_libraries(bench_csv_mem PRIVATE gelos::io)
add_custom_target(bench_io_run
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_io.sh ${PROJECT_BINARY_DIR}
  DEPENDS bench_io gelos_cli USES_TERMINAL)
# The C3D storage forms at corpus size: c3d_reencode makes the copies,
# bench_c3d_enc.sh measures bench_io c3d against raw on each.
add_executable(c3d_reencode c3d_reencode.c)
gelos_target_setup(c3d_reencode)
target_link_libraries(c3d_reencode PRIVATE m)

# Gap filling: bench_fill [--sets N] [--out FILE]; results in bench/results/fill.txt.
get_filename_component(GELOS_BENCH_SHARED "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
add_executable(bench_fill bench_fill.c)
gelos_target_setup(bench_fill)
target_compile_definitions(bench_fill PRIVATE GELOS_SHARED_DATA="${GELOS_BENCH_SHARED}")
target_link_libraries(bench_fill PRIVATE gelos::clean gelos::ingest gelos::synth gelos_dep_lapack m)

# Segmentation: gelos segment against scikit-learn (results/segment.txt).
add_custom_target(bench_segment
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_segment.sh $<TARGET_FILE:gelos_cli>
  DEPENDS gelos_cli
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  USES_TERMINAL)

# The GMM alone on a dumped PC1-PC2 matrix: bench_gmm DUMP/pc12.f64 [RESTARTS [THREADS [TOL]]].
add_executable(bench_gmm bench_gmm.c)
gelos_target_setup(bench_gmm)
target_link_libraries(bench_gmm PRIVATE gelos::segment)

# MLPG against SPTK's mlpg: bench/bench_mlpg.sh BUILD_DIR [FRAMES [DIM]].
add_executable(bench_mlpg bench_mlpg.c)
gelos_target_setup(bench_mlpg)
target_link_libraries(bench_mlpg PRIVATE gelos::hmm m)

# The Modbus server under 8 clients: bench/bench_serve.sh BUILD_DIR [CLIENTS [SECONDS]].
add_executable(bench_serve bench_serve.c)
gelos_target_setup(bench_serve)
target_link_libraries(bench_serve PRIVATE gelos::serve PkgConfig::MODBUS Threads::Threads m)

# Parameter generation against libHTSEngine: bench/bench_generate.sh
# BUILD_DIR CORPUS [RUNS] (hts_gen_peer needs Debian libhtsengine-dev).
find_library(GELOS_BENCH_HTS_ENGINE NAMES HTSEngine)
find_path(GELOS_BENCH_HTS_ENGINE_INCLUDE HTS_engine.h)
if(GELOS_BENCH_HTS_ENGINE AND GELOS_BENCH_HTS_ENGINE_INCLUDE)
  add_executable(hts_gen_peer hts_gen_peer.c)
  target_include_directories(hts_gen_peer PRIVATE ${GELOS_BENCH_HTS_ENGINE_INCLUDE})
  target_link_libraries(hts_gen_peer PRIVATE ${GELOS_BENCH_HTS_ENGINE} m)
endif()
