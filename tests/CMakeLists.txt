# One executable per module. Real-file tests read ../shared/data in place and
# exit 77 (reported as skipped) when it is absent.
get_filename_component(GELOS_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)

# Debian's python3 first: its numpy, scipy, pandas and scikit-learn are the
# peers of the numeric tests (another python3 on PATH may lack them).
find_program(GELOS_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(GELOS_PYTHON3 python3)

function(gelos_test name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  gelos_target_setup(${name})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    GELOS_SHARED_DATA="${GELOS_SHARED_DATA}"
    GELOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GELOS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    GELOS_PYTHON="${GELOS_PYTHON3}")
  target_link_libraries(${name} PRIVATE ${A_LIBS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
endfunction()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# The layering of DESIGN.md on the sources (includes and library links);
# layering_check_catches shows the check fails on a tree that breaks it.
# The tree is as clang-format (.clang-format) writes it; format_check_catches
# shows the check fails on a file that is not, and names it.
add_test(NAME format_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/format_check.sh ${PROJECT_SOURCE_DIR})
set(_fmt ${CMAKE_CURRENT_BINARY_DIR}/tmp/format_catches)
add_test(NAME format_check_catches COMMAND sh -c "rm -rf '${_fmt}' && mkdir -p '${_fmt}' && cp '${PROJECT_SOURCE_DIR}/.clang-format' '${_fmt}/' && cd '${_fmt}' && git init -q . && printf 'int  f( void ){return 1;}\\n' > bad.c && printf 'int g(void)\\n{\\n    return 2;\\n}\\n' > good.c && git add . && out=$('${CMAKE_CURRENT_SOURCE_DIR}/format_check.sh' '${_fmt}') ; rc=$? ; echo \"$out\" ; [ $rc = 77 ] && exit 77 ; [ $rc = 1 ] && echo \"$out\" | grep -q 'bad.c is not formatted' && ! echo \"$out\" | grep -q 'good.c' && echo \"$out\" | grep -q '1 of 2 files'")
set_tests_properties(format_check format_check_catches PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME layering_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering_check.sh ${PROJECT_SOURCE_DIR})
set(_lay ${CMAKE_CURRENT_BINARY_DIR}/tmp/layering_bad)
add_test(NAME layering_check_catches COMMAND sh -c "rm -rf '${_lay}' && mkdir -p '${_lay}/core' '${_lay}/io' '${_lay}/segment' '${_lay}/annotate' '${_lay}/render' && echo '#include \"gelos_core.h\"' > '${_lay}/core/gelos_core.h' && echo '#include \"gelos_segment.h\"' > '${_lay}/io/gelos_c3d.h' && echo '#include \"gelos_render.h\"' > '${_lay}/segment/gelos_segment.h' && echo '#include \"gelos_segment.h\"' > '${_lay}/annotate/corpus.c' && : > '${_lay}/render/gelos_render.h' && out=$('${CMAKE_CURRENT_SOURCE_DIR}/layering_check.sh' '${_lay}') ; rc=$? ; echo \"$out\" ; [ $rc = 1 ] && echo \"$out\" | grep -q 'io/gelos_c3d.h:1: includes gelos_segment.h' && echo \"$out\" | grep -q 'segment/gelos_segment.h:1: includes gelos_render.h' && echo \"$out\" | grep -q 'annotate/corpus.c:1: includes gelos_segment.h' && echo \"$out\" | grep -q '3 includes'")
gelos_test(test_core SOURCES test_core.c LIBS gelos::core)
# gelos_cleanup_run while another thread writes: nothing created or renamed
# into place after it, what was in flight removed (the registry's steps).
gelos_test(test_cleanup_race SOURCES test_cleanup_race.c LIBS gelos::core Threads::Threads)
# The FILE* doors of the readers that had only path and memory ones.
gelos_test(test_doors SOURCES test_doors.c LIBS gelos::hmm gelos::ingest gelos::io)
gelos_test(test_json SOURCES test_json.c LIBS gelos::io)
gelos_test(test_manifest SOURCES test_manifest.c LIBS gelos::io)
gelos_test(test_ingest SOURCES test_ingest.c LIBS gelos::ingest)
gelos_test(test_captures SOURCES test_captures.c LIBS gelos::ingest m)
add_test(NAME captures_seeds COMMAND sh -c "rm -rf '${CMAKE_CURRENT_BINARY_DIR}/tmp/captures_seeds' && mkdir -p '${CMAKE_CURRENT_BINARY_DIR}/tmp/captures_seeds' && '$<TARGET_FILE:test_captures>' --seeds '${CMAKE_CURRENT_BINARY_DIR}/tmp/captures_seeds'")
set_tests_properties(captures_seeds PROPERTIES FIXTURES_SETUP captures_seeds)
add_test(NAME captures_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/captures_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp ${GELOS_SHARED_DATA})
set_tests_properties(captures_cli PROPERTIES FIXTURES_REQUIRED captures_seeds)
gelos_test(test_headpose SOURCES test_headpose.c LIBS gelos::ingest m)
add_test(NAME test_headpose_arena COMMAND test_headpose arena)
set_tests_properties(test_headpose_arena PROPERTIES SKIP_RETURN_CODE 77)
gelos_test(test_roundtrip SOURCES test_roundtrip.c LIBS gelos::synth)

add_test(NAME test_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
# The writer lock, kill points, signals and leftovers (tests/guard_cli.sh).
add_test(NAME guard_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/guard_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(guard_cli PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME annotations_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/annotations_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
add_test(NAME determinism_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/determinism_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(determinism_cli annotations_cli PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME labels_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/labels_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
# What a corpus records of its inputs and checks (tests/provenance_cli.sh).
add_test(NAME provenance_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/provenance_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(provenance_cli PROPERTIES SKIP_RETURN_CODE 77)
# Failed writes say why and where: a full disk, an empty output path (tests/diskfull_cli.sh).
add_test(NAME diskfull_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/diskfull_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(diskfull_cli PROPERTIES SKIP_RETURN_CODE 77)
# render's and eval's temporaries removed on SIGTERM (tests/tempfiles_cli.sh).
add_test(NAME tempfiles_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tempfiles_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
add_test(NAME scan_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scan_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
string(REPLACE ";" " " _san "${GELOS_SAN_FLAGS}")
add_test(NAME test_install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${PROJECT_BINARY_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/tmp ${PROJECT_VERSION} "${_san}")
# gelos-io alone: its pkg-config file and CMake component, no C++ runtime or
# OpenCV in what it links
add_test(NAME test_install_io COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_install_io.sh ${PROJECT_BINARY_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/tmp ${PROJECT_VERSION} "${_san}")
set_tests_properties(test_install_io PROPERTIES SKIP_RETURN_CODE 77)
gelos_test(test_text SOURCES test_text.c LIBS gelos::core)
# The number parser against strtod: 3 million strings in test_numparse (as
# the tree is built, sanitizers included); 100 million in numparse_slow, by
# the same program built optimised and without sanitizers from the parser's
# own sources (under ASan it took 5 min, optimised 1-2 min).
gelos_test(test_numparse SOURCES test_numparse.c LIBS gelos::core)
set(_np ${PROJECT_SOURCE_DIR}/core)
add_executable(test_numparse_opt test_numparse.c ${_np}/numparse.c ${_np}/text.c ${_np}/clocale.c
               ${_np}/alloc.c ${_np}/diag.c ${_np}/status.c)
target_include_directories(test_numparse_opt PRIVATE ${_np} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(test_numparse_opt PRIVATE -O2 -fno-sanitize=all)
target_link_options(test_numparse_opt PRIVATE -fno-sanitize=all)
target_compile_definitions(test_numparse_opt PRIVATE _POSIX_C_SOURCE=200809L
  GELOS_SHARED_DATA="${GELOS_SHARED_DATA}" GELOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GELOS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp" GELOS_PYTHON="${GELOS_PYTHON3}")
target_link_libraries(test_numparse_opt PRIVATE Threads::Threads m)
add_test(NAME numparse_slow COMMAND test_numparse_opt 100000000 2)
set_tests_properties(numparse_slow PROPERTIES LABELS slow)
gelos_test(test_c3d SOURCES test_c3d.c LIBS gelos::io)
gelos_test(test_c3d_corrupt SOURCES test_c3d_corrupt.c LIBS gelos::io)
# The C3D writer's points: the same bytes from its AVX-512, SSE2 and plain C
# loops (io/c3d.c compiled into c3d_write_bits_noclone and _portable), and
# the library's against numpy's float32 of the same doubles.
# NAME (NAME.c with the library) and NAME_noclone, NAME_portable: NAME.c with
# io/c3d.c compiled in without the AVX-512 clones, and with plain C loops.
function(gelos_c3d_variants name)
  add_executable(${name} ${name}.c)
  gelos_target_setup(${name})
  target_link_libraries(${name} PRIVATE gelos::io)
  foreach(_v noclone portable)
    add_executable(${name}_${_v} ${name}.c ${PROJECT_SOURCE_DIR}/io/c3d.c)
    gelos_target_setup(${name}_${_v})
    target_include_directories(${name}_${_v} PRIVATE ${PROJECT_SOURCE_DIR}/io)
    target_link_libraries(${name}_${_v} PRIVATE gelos::io m)
  endforeach()
  target_compile_definitions(${name}_noclone PRIVATE GELOS_NO_CLONES=1 GELOS_BUILDING=1)
  target_compile_definitions(${name}_portable PRIVATE GELOS_C3D_PORTABLE=1 GELOS_BUILDING=1)
endfunction()
gelos_c3d_variants(c3d_write_bits)
add_test(NAME c3d_write_bits COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/c3d_write_bits_check.sh
         $<TARGET_FILE:c3d_write_bits> $<TARGET_FILE:c3d_write_bits_noclone>
         $<TARGET_FILE:c3d_write_bits_portable> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set(_cwn ${CMAKE_CURRENT_BINARY_DIR}/tmp/c3d_write_numpy)
add_test(NAME c3d_write_numpy COMMAND sh -c "rm -rf '${_cwn}' && mkdir -p '${_cwn}' && '$<TARGET_FILE:c3d_write_bits>' '${_cwn}' > /dev/null && '${GELOS_PYTHON3}' '${CMAKE_CURRENT_SOURCE_DIR}/c3d_write_numpy.py' '${_cwn}'")
set_tests_properties(c3d_write_numpy PROPERTIES SKIP_RETURN_CODE 77)
# The reader's integer and VAX points: the same bits from its AVX-512 loop
# (the library's, where the CPU has it), its SSE2 loop (io/c3d.c compiled
# into c3d_read_bits_noclone) and the plain C one (_portable), on c3d.org's
# samples in every processor type and form.
gelos_c3d_variants(c3d_read_bits)
set(_crb)
foreach(_s s01_Eb015pi s01_Eb015pr s01_Eb015si s01_Eb015sr s01_Eb015vi s01_Eb015vr s02_dec_int
        s02_dec_real s02_pc_int s02_sgi_int s03_gait-pig-nz s07_16bitanalog s08_TESTBPI s08_TESTDPI
        s16_basketball s29_Facial-Sing ezc3d_Qualisys ezc3d_Vicon)
  list(APPEND _crb ${GELOS_SHARED_DATA}/c3d/${_s}.c3d)
endforeach()
add_test(NAME c3d_read_bits COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/c3d_read_bits_check.sh
         $<TARGET_FILE:c3d_read_bits> $<TARGET_FILE:c3d_read_bits_noclone>
         $<TARGET_FILE:c3d_read_bits_portable> ${CMAKE_CURRENT_BINARY_DIR}/tmp ${_crb})
set_tests_properties(c3d_read_bits PROPERTIES SKIP_RETURN_CODE 77)
gelos_test(test_motive SOURCES test_motive.c LIBS gelos::io)
gelos_test(test_motive_threads SOURCES test_motive_threads.c LIBS gelos::io m)
# The Motive reader's four-cells-at-a-time row step against strtod (its
# source built in: it is internal to io/); skipped without AVX-512.
# io_prefault: the pages of a range not mapped yet, and only those.
gelos_test(test_prefault SOURCES test_prefault.c ${PROJECT_SOURCE_DIR}/io/prefault.c)
target_include_directories(test_prefault PRIVATE ${PROJECT_SOURCE_DIR}/io)
gelos_test(test_csv_wide SOURCES test_csv_wide.c ${PROJECT_SOURCE_DIR}/io/csv_wide.c LIBS m)
target_include_directories(test_csv_wide PRIVATE ${PROJECT_SOURCE_DIR}/io)
gelos_test(test_trc SOURCES test_trc.c LIBS gelos::io m)
gelos_test(test_qtm SOURCES test_qtm.c LIBS gelos::io m)
gelos_test(test_columns SOURCES test_columns.c LIBS gelos::io m)

# Synthetic corpus and its formats. synth_check runs the full preset (about
# 1 GB written, then removed) and checks it with numpy; it needs Debian's
# python3-numpy and is reported as skipped without it.
gelos_test(test_wav_htk SOURCES test_wav_htk.c LIBS gelos::io)
gelos_test(test_synth SOURCES test_synth.c LIBS gelos::synth)
if(GELOS_PYTHON3)
  add_test(NAME synth_check
           COMMAND ${GELOS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/synth_check.py
                   $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp --preset full)
  set_tests_properties(synth_check PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()

# Smoke runs of the fuzz targets: seeds from the sample corpus the suite
# writes (tests/tmp/seeds) and from the shared real files when present.
set(_seed ${CMAKE_CURRENT_BINARY_DIR}/tmp/seeds)
add_test(NAME fuzz_seeds COMMAND sh -c "rm -rf '${_seed}' && '$<TARGET_FILE:gelos_cli>' synth --preset small --seed 7 --no-audio -n 3 -o '${_seed}' > /dev/null && '$<TARGET_FILE:gelos_cli>' ingest '${_seed}' -o '${_seed}-corpus' > /dev/null && '$<TARGET_FILE:gelos_cli>' segment --no-pictures '${_seed}-corpus' > /dev/null")
set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds)
foreach(target c3d motive trc qtm columns)
  add_executable(fuzz_smoke_${target} fuzz_smoke.c ${PROJECT_SOURCE_DIR}/fuzz/fuzz_${target}.c)
  gelos_target_setup(fuzz_smoke_${target})
  target_link_libraries(fuzz_smoke_${target} PRIVATE gelos::io)
endforeach()
add_test(NAME fuzz_smoke_c3d COMMAND fuzz_smoke_c3d ${_seed}/c3d/s1_u001.c3d
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/captures_seeds/scale_disagree.c3d
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/captures_seeds/param_overrun.c3d
  ${GELOS_SHARED_DATA}/c3d/s02_pc_int.c3d ${GELOS_SHARED_DATA}/c3d/s02_dec_real.c3d
  ${GELOS_SHARED_DATA}/c3d/s02_sgi_int.c3d ${GELOS_SHARED_DATA}/c3d/s16_basketball.c3d)
add_test(NAME fuzz_smoke_motive COMMAND fuzz_smoke_motive ${_seed}/s1_u001.csv
  ${GELOS_SHARED_DATA}/optitrack/olin_legacy_rowformat_v1.1.csv
  ${GELOS_SHARED_DATA}/optitrack/ha5dzs_test_markers_enabled_v1.23.csv
  ${GELOS_SHARED_DATA}/optitrack/pathviewr_motive_example_rigidbodies_v1.23.csv
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/captures_seeds/jump_cut.csv)
# the patch scanner of gelos fill, seeded like the reader and with the
# fixtures test_fill_patch writes
add_executable(fuzz_smoke_motive_patch fuzz_smoke.c ${PROJECT_SOURCE_DIR}/fuzz/fuzz_motive_patch.c)
gelos_target_setup(fuzz_smoke_motive_patch)
target_link_libraries(fuzz_smoke_motive_patch PRIVATE gelos::io)
add_test(NAME fuzz_smoke_motive_patch COMMAND fuzz_smoke_motive_patch
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/lib_patch_v12.csv ${CMAKE_CURRENT_BINARY_DIR}/tmp/lib_patch_v12_crlf.csv
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/lib_patch_legacy.csv
  ${GELOS_SHARED_DATA}/optitrack/olin_legacy_rowformat_v1.1.csv
  ${GELOS_SHARED_DATA}/optitrack/ha5dzs_test_markers_enabled_v1.23.csv
  ${GELOS_SHARED_DATA}/optitrack/pathviewr_motive_example_rigidbodies_v1.23.csv
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/captures_seeds/jump_cut.csv)
set_tests_properties(fuzz_smoke_motive_patch PROPERTIES FIXTURES_REQUIRED "captures_seeds;fill_patch_fixtures" SKIP_RETURN_CODE 77)
# the C3D patch writer of gelos fill: integer files of the three processor
# types, a float file, one with analog data and events
add_executable(fuzz_smoke_c3d_patch fuzz_smoke.c ${PROJECT_SOURCE_DIR}/fuzz/fuzz_c3d_patch.c)
gelos_target_setup(fuzz_smoke_c3d_patch)
target_link_libraries(fuzz_smoke_c3d_patch PRIVATE gelos::io)
add_test(NAME fuzz_smoke_c3d_patch COMMAND fuzz_smoke_c3d_patch ${_seed}/c3d/s1_u001.c3d
  ${CMAKE_CURRENT_BINARY_DIR}/tmp/captures_seeds/scale_disagree.c3d
  ${GELOS_SHARED_DATA}/c3d/s02_pc_int.c3d ${GELOS_SHARED_DATA}/c3d/s02_dec_real.c3d
  ${GELOS_SHARED_DATA}/c3d/s02_sgi_int.c3d ${GELOS_SHARED_DATA}/c3d/s16_basketball.c3d
  ${GELOS_SHARED_DATA}/c3d/s07_16bitanalog.c3d)
set_tests_properties(fuzz_smoke_c3d_patch PROPERTIES FIXTURES_REQUIRED "fuzz_seeds;captures_seeds" SKIP_RETURN_CODE 77)
set(_fix ${CMAKE_CURRENT_SOURCE_DIR}/fixtures)
add_test(NAME fuzz_smoke_trc COMMAND fuzz_smoke_trc ${_fix}/laugh_s2_u014.trc
  ${GELOS_SHARED_DATA}/trc/btkdata_Knee.trc ${GELOS_SHARED_DATA}/trc/pyomeca_markers.trc)
add_test(NAME fuzz_smoke_qtm COMMAND fuzz_smoke_qtm ${_fix}/laugh_s2_u015.tsv
  ${GELOS_SHARED_DATA}/qtm/imusim_stand_3D.tsv ${GELOS_SHARED_DATA}/qtm/reiv27_Measurement2.tsv)
add_test(NAME fuzz_smoke_columns COMMAND fuzz_smoke_columns ${_fix}/laugh_s2_u016.csv
  ${_fix}/laugh_s2_u017.txt)
set_tests_properties(fuzz_smoke_trc fuzz_smoke_qtm fuzz_smoke_columns PROPERTIES SKIP_RETURN_CODE 77)
set_tests_properties(fuzz_smoke_c3d fuzz_smoke_motive PROPERTIES FIXTURES_REQUIRED "fuzz_seeds;captures_seeds" SKIP_RETURN_CODE 77)

# The sample takes committed in samples/data are exactly what the generator
# writes (scripts/regen-samples rewrites them after a change to the model).
add_test(NAME samples_data COMMAND sh -c "rm -rf '${CMAKE_CURRENT_BINARY_DIR}/tmp/samples_data' && '$<TARGET_FILE:gelos_cli>' synth --preset small -n 3 --seed 1 -o '${CMAKE_CURRENT_BINARY_DIR}/tmp/samples_data' > /dev/null && diff -r '${PROJECT_SOURCE_DIR}/samples/data' '${CMAKE_CURRENT_BINARY_DIR}/tmp/samples_data' && echo 'samples/data matches the generator'")
gelos_test(test_clean SOURCES test_clean.c LIBS gelos::clean m)
gelos_test(test_clean_spline SOURCES test_clean_spline.c LIBS gelos::clean m)
gelos_test(test_clean_corpus SOURCES test_clean_corpus.c fixture_corpus.c LIBS gelos::clean gelos::ingest gelos::synth m)
gelos_test(test_htkparam SOURCES test_htkparam.c LIBS gelos::io)
gelos_test(test_textgrid SOURCES test_textgrid.c LIBS gelos::io)
gelos_test(test_eaf SOURCES test_eaf.c LIBS gelos::io)
gelos_test(test_segment SOURCES test_segment.c fixture_corpus.c LIBS gelos::segment gelos::render gelos::ingest gelos::synth m)
gelos_test(test_corpus_stream SOURCES test_corpus_stream.c fixture_corpus.c LIBS gelos::segment gelos::clean gelos::ingest gelos::synth m)
gelos_test(test_render SOURCES test_render.c LIBS gelos::render gelos::hmm)
# videos decoded by OpenCV and ffprobe; the review page in headless Chromium
add_executable(render_probe render_probe.c)
gelos_target_setup(render_probe)
target_link_libraries(render_probe PRIVATE gelos::render)
add_test(NAME render_videos COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/render_video_check.sh
  $<TARGET_FILE:gelos_cli> $<TARGET_FILE:render_probe> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
add_test(NAME review_page COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/review_page_check.sh
  $<TARGET_FILE:gelos_cli> ${GELOS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(render_videos review_page PROPERTIES SKIP_RETURN_CODE 77)
gelos_test(test_annotate SOURCES test_annotate.c LIBS gelos::annotate m)
# annotate: a small corpus annotated once (fixture), then read by the peers
# that annotators and trainers use: Praat (TextGrid), xmllint (EAF), SPTK
# (cmp deltas); each skips (77) when its tool is absent.
set(_ann ${CMAKE_CURRENT_BINARY_DIR}/tmp/annotate)
add_test(NAME annotate_corpus COMMAND sh -c "rm -rf '${_ann}' && '$<TARGET_FILE:gelos_cli>' synth --preset small -n 3 --seed 3 --no-c3d -o '${_ann}/raw' > /dev/null && '$<TARGET_FILE:gelos_cli>' ingest '${_ann}/raw' -o '${_ann}/corpus' > /dev/null && '$<TARGET_FILE:gelos_cli>' annotate '${_ann}/corpus' --face-labels '${_ann}/raw/truth' --truth '${_ann}/raw/truth'")
set_tests_properties(annotate_corpus PROPERTIES FIXTURES_SETUP annotate_corpus)
add_test(NAME praat_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/praat_check.sh $<TARGET_FILE:gelos_cli>
         ${_ann}/corpus ${CMAKE_CURRENT_BINARY_DIR}/tmp)
add_test(NAME eaf_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/eaf_check.sh ${_ann}/corpus)
add_test(NAME sptk_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sptk_check.sh ${_ann}/corpus)
set_tests_properties(praat_check eaf_check sptk_check PROPERTIES FIXTURES_REQUIRED annotate_corpus SKIP_RETURN_CODE 77)
add_test(NAME annotate_roundtrip COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/annotate_roundtrip.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(annotate_roundtrip PROPERTIES SKIP_RETURN_CODE 77)
gelos_test(test_train SOURCES test_train.c LIBS gelos::hmm)
# gelos train on broken copies of the annotated corpus: exit 1, the file
# named, models/ unchanged; --help and exit 2 for bad options.
add_test(NAME train_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/train_cli.sh $<TARGET_FILE:gelos_cli>
         ${CMAKE_CURRENT_BINARY_DIR}/tmp ${_ann}/corpus)
set_tests_properties(train_cli PROPERTIES FIXTURES_REQUIRED annotate_corpus)
# The training figures of the README on a full corpus of an unused seed
# (slow: ctest -L slow).
add_executable(laugh_batch laugh_batch.c)
gelos_target_setup(laugh_batch)
target_link_libraries(laugh_batch PRIVATE gelos::hmm gelos::io)
add_test(NAME train_full COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/train_full.sh $<TARGET_FILE:gelos_cli>
         ${CMAKE_CURRENT_BINARY_DIR}/tmp $<TARGET_FILE:laugh_batch> $<TARGET_FILE:test_laugh>)
set_tests_properties(train_full PROPERTIES LABELS slow TIMEOUT 3000)
# The accuracy figures of README.md and bench/README.md on a full corpus
# of a seed used nowhere else.
add_test(NAME headline_full COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/headline_full.sh $<TARGET_FILE:gelos_cli>
         ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(headline_full PROPERTIES LABELS slow TIMEOUT 3000)

# Training spread over shards (files, pass by pass) and over MPI ranks:
# byte-identical models.
if(TARGET gelos_train_mpi)
  set(_mpi $<TARGET_FILE:gelos_train_mpi>)
else()
  set(_mpi /nonexistent)
endif()
foreach(mode files mpi)
  add_test(NAME train_shards_${mode} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/train_shards.sh ${mode}
           $<TARGET_FILE:gelos_cli> ${_mpi} ${CMAKE_CURRENT_BINARY_DIR}/tmp ${_ann}/corpus)
  set_tests_properties(train_shards_${mode} PROPERTIES FIXTURES_REQUIRED annotate_corpus
                       SKIP_RETURN_CODE 77 TIMEOUT 900)
endforeach()

# hmm/: the HSMM forward-backward of one label against a brute-force
# enumeration of every segmentation (numpy).
add_executable(hsmm_tool hsmm_tool.c)
gelos_target_setup(hsmm_tool)
target_link_libraries(hsmm_tool PRIVATE gelos::hmm)
if(GELOS_PYTHON3)
  add_test(NAME hsmm_check
           COMMAND ${GELOS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/hsmm_check.py
                   $<TARGET_FILE:hsmm_tool> ${CMAKE_CURRENT_BINARY_DIR}/tmp/hsmm)
  set_tests_properties(hsmm_check PROPERTIES SKIP_RETURN_CODE 77)
endif()

# hmm/: MLPG against numpy (dense solve, every frame) and SPTK's mlpg.
gelos_test(test_hmm SOURCES test_hmm.c LIBS gelos::hmm gelos::io m)
gelos_test(test_locale SOURCES test_locale.c LIBS gelos::hmm gelos::io m)
# numeric/: solve, Cholesky, covariance and eigenpairs against numpy.
add_executable(linalg_tool linalg_tool.c)
gelos_target_setup(linalg_tool)
target_link_libraries(linalg_tool PRIVATE gelos::numeric)
if(GELOS_PYTHON3)
  add_test(NAME linalg_check
           COMMAND ${GELOS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/linalg_check.py $<TARGET_FILE:linalg_tool>)
  set_tests_properties(linalg_check PROPERTIES SKIP_RETURN_CODE 77)
endif()
add_executable(mlpg_tool mlpg_tool.c)
gelos_target_setup(mlpg_tool)
target_link_libraries(mlpg_tool PRIVATE gelos::hmm)
if(GELOS_PYTHON3)
  add_test(NAME mlpg_check
           COMMAND ${GELOS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/mlpg_check.py
                   $<TARGET_FILE:mlpg_tool> ${CMAKE_CURRENT_BINARY_DIR}/tmp/mlpg)
  set_tests_properties(mlpg_check PROPERTIES SKIP_RETURN_CODE 77)
endif()
# Eye blinks: detection against a synthetic corpus's truth, densities
# against scipy (on takes/: the blink code needs absolute positions).
add_executable(blink_tool blink_tool.c)
gelos_target_setup(blink_tool)
target_link_libraries(blink_tool PRIVATE gelos::hmm gelos::io)
if(GELOS_PYTHON3)
  set(_bl ${CMAKE_CURRENT_BINARY_DIR}/tmp/blinks)
  add_test(NAME blink_check COMMAND sh -c "rm -rf '${_bl}' && '$<TARGET_FILE:gelos_cli>' synth --preset small --seed 11 --no-audio -o '${_bl}/raw' > /dev/null && '$<TARGET_FILE:gelos_cli>' ingest '${_bl}/raw' -o '${_bl}/corpus' > /dev/null && '${GELOS_PYTHON3}' '${CMAKE_CURRENT_SOURCE_DIR}/blink_check.py' '$<TARGET_FILE:blink_tool>' '${_bl}/corpus/takes' '${_bl}/raw/truth' && '$<TARGET_FILE:gelos_cli>' blinks '${_bl}/corpus' --truth '${_bl}/raw/truth' && test -s '${_bl}/corpus/models/blinks.json' && test -s '${_bl}/corpus/models/blinks.png'")
  set_tests_properties(blink_check PROPERTIES SKIP_RETURN_CODE 77 FIXTURES_SETUP blink_corpus)
  add_executable(fuzz_smoke_blink_model fuzz_smoke.c ${PROJECT_SOURCE_DIR}/fuzz/fuzz_blink_model.c)
  gelos_target_setup(fuzz_smoke_blink_model)
  target_link_libraries(fuzz_smoke_blink_model PRIVATE gelos::hmm)
  add_test(NAME fuzz_smoke_blink_model COMMAND fuzz_smoke_blink_model ${_bl}/corpus/models/blinks.json)
  set_tests_properties(fuzz_smoke_blink_model PROPERTIES FIXTURES_REQUIRED blink_corpus SKIP_RETURN_CODE 77)
endif()
add_test(NAME test_segment_sklearn
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/segment_sklearn.py $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(test_segment_sklearn PROPERTIES SKIP_RETURN_CODE 77)
# Allocation failures at every stage entry point (tests/test_stage_alloc.c).
add_executable(test_stage_alloc test_stage_alloc.c)
gelos_target_setup(test_stage_alloc)
target_include_directories(test_stage_alloc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_stage_alloc PRIVATE GELOS_SHARED_DATA="${GELOS_SHARED_DATA}")
target_link_libraries(test_stage_alloc PRIVATE gelos::clean gelos::segment gelos::annotate gelos::hmm m)
add_test(NAME test_stage_alloc COMMAND test_stage_alloc $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(test_stage_alloc PROPERTIES LABELS slow TIMEOUT 3000)
# GMM fits: the same bits on 1-8 threads and with or without the AVX2 clone
# of the EM loop (gmm_bits_noclone compiles segment/gmm.c without it).
add_executable(gmm_bits gmm_bits.c)
gelos_target_setup(gmm_bits)
target_link_libraries(gmm_bits PRIVATE gelos::segment m)
add_executable(gmm_bits_noclone gmm_bits.c ${PROJECT_SOURCE_DIR}/segment/gmm.c)
gelos_target_setup(gmm_bits_noclone)
target_include_directories(gmm_bits_noclone PRIVATE ${PROJECT_SOURCE_DIR}/segment)
target_compile_definitions(gmm_bits_noclone PRIVATE GELOS_NO_CLONES=1 GELOS_BUILDING=1)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/segment/gmm.c PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
endif()
target_link_libraries(gmm_bits_noclone PRIVATE gelos::corpus Threads::Threads m)
add_test(NAME gmm_bits COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/gmm_bits_check.sh $<TARGET_FILE:gmm_bits>
         $<TARGET_FILE:gmm_bits_noclone> ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# Smoke runs of the other parsers' fuzz targets, seeded from the annotated
# corpus of the annotate_corpus fixture and the shipped marker sets.
foreach(f textgrid eaf htk_lab htkparam pca wav markerset hts_win hts_question hts_list)
  add_executable(fuzz_smoke_${f} fuzz_smoke.c ${PROJECT_SOURCE_DIR}/fuzz/fuzz_${f}.c)
  gelos_target_setup(fuzz_smoke_${f})
  target_link_libraries(fuzz_smoke_${f} PRIVATE gelos::ingest)
endforeach()
set(_c ${_ann}/corpus)
add_test(NAME fuzz_smoke_textgrid COMMAND fuzz_smoke_textgrid ${_c}/annotations/s1_u001.TextGrid ${_c}/annotations/s2_u003.TextGrid)
add_test(NAME fuzz_smoke_eaf COMMAND fuzz_smoke_eaf ${_c}/annotations/s1_u001.eaf ${_c}/annotations/s2_u003.eaf)
add_test(NAME fuzz_smoke_htk_lab COMMAND fuzz_smoke_htk_lab ${_c}/hts/face/labels/mono/s1_u001.lab ${_c}/hts/head/labels/full/s1_u001.lab)
add_test(NAME fuzz_smoke_htkparam COMMAND fuzz_smoke_htkparam ${_c}/hts/face/cmp/s1_u001.cmp)
add_test(NAME fuzz_smoke_wav COMMAND fuzz_smoke_wav ${_ann}/raw/s1_u001.wav)
add_test(NAME fuzz_smoke_hts_win COMMAND fuzz_smoke_hts_win ${_c}/hts/face/win/pc.win1 ${_c}/hts/face/win/pc.win2 ${_c}/hts/face/win/pc.win3)
add_test(NAME fuzz_smoke_hts_question COMMAND fuzz_smoke_hts_question ${_c}/hts/face/questions/questions_qst001.hed
  ${_c}/hts/head/questions/questions_qst001.hed)
add_test(NAME fuzz_smoke_hts_list COMMAND fuzz_smoke_hts_list ${_c}/hts/face/lists/full.list
  ${_c}/hts/head/lists/mono.list)
add_test(NAME fuzz_smoke_pca COMMAND fuzz_smoke_pca ${_seed}-corpus/segment/pca_face.txt ${_seed}-corpus/segment/pca_head.txt)
add_test(NAME fuzz_smoke_markerset COMMAND fuzz_smoke_markerset
  ${PROJECT_SOURCE_DIR}/ingest/markersets/avlasyn33.txt ${PROJECT_SOURCE_DIR}/ingest/markersets/arena-facial.txt)
set_tests_properties(fuzz_smoke_textgrid fuzz_smoke_eaf fuzz_smoke_htk_lab fuzz_smoke_htkparam
  fuzz_smoke_wav fuzz_smoke_hts_win fuzz_smoke_hts_question fuzz_smoke_hts_list PROPERTIES
  FIXTURES_REQUIRED annotate_corpus SKIP_RETURN_CODE 77)
set_tests_properties(fuzz_smoke_pca PROPERTIES FIXTURES_REQUIRED fuzz_seeds SKIP_RETURN_CODE 77)
# The corrections' records: a TextGrid imported into a copy of the
# annotated corpus gives the seeds (.meta, the corrected labels, the
# export's .fnv record).
add_executable(fuzz_smoke_corrections fuzz_smoke.c ${PROJECT_SOURCE_DIR}/fuzz/fuzz_corrections.c)
gelos_target_setup(fuzz_smoke_corrections)
target_link_libraries(fuzz_smoke_corrections PRIVATE gelos::annotate)
set(_corr ${CMAKE_CURRENT_BINARY_DIR}/tmp/corrections_seeds)
add_test(NAME corrections_seeds COMMAND sh -c "rm -rf '${_corr}' && cp -r '${_c}' '${_corr}' && '$<TARGET_FILE:gelos_cli>' import '${_corr}' '${_corr}/annotations/s1_u001.TextGrid' && test -s '${_corr}/corrections/s1_u001.meta'")
set_tests_properties(corrections_seeds PROPERTIES FIXTURES_REQUIRED annotate_corpus FIXTURES_SETUP corrections_seeds)
add_test(NAME fuzz_smoke_corrections COMMAND fuzz_smoke_corrections ${_corr}/corrections/s1_u001.meta
  ${_corr}/corrections/s1_u001.face.lab ${_corr}/annotations/.gelos/s1_u001.TextGrid.fnv)
set_tests_properties(fuzz_smoke_corrections PROPERTIES FIXTURES_REQUIRED corrections_seeds SKIP_RETURN_CODE 77)

# JSON: the reader against Python's json module on random and invalid
# documents (json_echo prints each document back compact; skipped, 77,
# without Debian's python3), and a smoke run of its fuzz target seeded with
# the manifests and reports of the fuzz_seeds and annotate_corpus fixtures.
add_executable(json_echo json_echo.c)
gelos_target_setup(json_echo)
target_link_libraries(json_echo PRIVATE gelos::io)
add_test(NAME json_python_check
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/json_python_check.py $<TARGET_FILE:json_echo> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(json_python_check PROPERTIES SKIP_RETURN_CODE 77)
add_executable(fuzz_smoke_json fuzz_smoke.c ${PROJECT_SOURCE_DIR}/fuzz/fuzz_json.c)
gelos_target_setup(fuzz_smoke_json)
target_link_libraries(fuzz_smoke_json PRIVATE gelos::io)
add_test(NAME fuzz_smoke_json COMMAND fuzz_smoke_json ${_seed}-corpus/manifest.json
  ${_seed}-corpus/segment/report.json ${_seed}/truth/manifest.json ${_seed}/truth/artefacts.json
  ${_c}/manifest.json ${_c}/hts/report.json)
set_tests_properties(fuzz_smoke_json PROPERTIES FIXTURES_REQUIRED "fuzz_seeds;annotate_corpus"
  SKIP_RETURN_CODE 77)
# Decision-tree clustering: planted splits, the MDL factor and min_occ,
# errors, allocation failures; and (cluster_numpy) the trees and their
# log-likelihoods against cluster_check.py's grower in numpy.
gelos_test(test_cluster SOURCES test_cluster.c LIBS gelos::hmm)
if(GELOS_PYTHON3)
  add_test(NAME cluster_numpy COMMAND test_cluster --numpy)
  set_tests_properties(cluster_numpy PROPERTIES SKIP_RETURN_CODE 77)
endif()

# Voices: gelos's model file and the .htsvoice (random voices, corrupt
# inputs, allocation failures, Debian's slt voice when installed); the
# .htsvoice against Debian's hts_engine API and program (skipped, 77,
# without libhtsengine-dev or htsengine).
gelos_test(test_voice SOURCES test_voice.c LIBS gelos::io m)
set_tests_properties(test_voice PROPERTIES FIXTURES_SETUP voice_seeds)
find_path(GELOS_HTS_ENGINE_INCLUDE HTS_engine.h)
find_library(GELOS_HTS_ENGINE_LIB NAMES HTSEngine libHTSEngine.a)
find_program(GELOS_HTS_ENGINE_PROGRAM hts_engine)
gelos_test(test_htsvoice_engine SOURCES test_htsvoice_engine.c LIBS gelos::io m)
if(GELOS_HTS_ENGINE_INCLUDE AND GELOS_HTS_ENGINE_LIB)
  target_include_directories(test_htsvoice_engine SYSTEM PRIVATE ${GELOS_HTS_ENGINE_INCLUDE})
  target_link_libraries(test_htsvoice_engine PRIVATE ${GELOS_HTS_ENGINE_LIB} m)
  target_compile_definitions(test_htsvoice_engine PRIVATE GELOS_HAVE_HTS_ENGINE=1)
endif()
if(GELOS_HTS_ENGINE_PROGRAM)
  target_compile_definitions(test_htsvoice_engine PRIVATE
    GELOS_HTS_ENGINE_PROGRAM="${GELOS_HTS_ENGINE_PROGRAM}")
endif()
# The voices gelos trains: a small corpus through every stage (fixture),
# then every context of its full_all.list through gelos, libHTSEngine and
# /usr/bin/hts_engine -ot, face and head (skipped, 77, without them).
set(_ec ${CMAKE_CURRENT_BINARY_DIR}/tmp/engine_corpus)
add_test(NAME engine_corpus COMMAND sh -c "rm -rf '${_ec}' && '$<TARGET_FILE:gelos_cli>' synth --preset small --seed 3 --no-audio -o '${_ec}/raw' > /dev/null && '$<TARGET_FILE:gelos_cli>' pipeline '${_ec}/raw' -o '${_ec}/corpus' > /dev/null")
set_tests_properties(engine_corpus PROPERTIES FIXTURES_SETUP engine_corpus TIMEOUT 300)
add_test(NAME test_htsvoice_engine_corpus COMMAND test_htsvoice_engine --corpus ${_ec}/corpus)
set_tests_properties(test_htsvoice_engine_corpus PROPERTIES FIXTURES_REQUIRED engine_corpus
  SKIP_RETURN_CODE 77)
foreach(f voice htsvoice)
  add_executable(fuzz_smoke_${f} fuzz_smoke.c ${PROJECT_SOURCE_DIR}/fuzz/fuzz_${f}.c)
  gelos_target_setup(fuzz_smoke_${f})
  target_link_libraries(fuzz_smoke_${f} PRIVATE gelos::io)
endforeach()
set(_vs ${CMAKE_CURRENT_BINARY_DIR}/tmp/voice_seeds)
add_test(NAME fuzz_smoke_voice COMMAND fuzz_smoke_voice ${_vs}/small.gvoice ${_vs}/random.gvoice)
add_test(NAME fuzz_smoke_htsvoice COMMAND fuzz_smoke_htsvoice ${_vs}/small.htsvoice
  ${_vs}/random.htsvoice)
set_tests_properties(fuzz_smoke_voice fuzz_smoke_htsvoice PROPERTIES
  FIXTURES_REQUIRED voice_seeds SKIP_RETURN_CODE 77)

# Generation: the stages on a small voice (durations, MSD, GV, errors,
# allocation failures), and gelos generate against /usr/bin/hts_engine on labels festival
# dumps for Debian's slt voice (skipped, 77, without festival, the voice or
# hts_engine).
gelos_test(test_generate SOURCES test_generate.c LIBS gelos::hmm gelos::io m)
add_test(NAME gen_slt COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/gen_slt.sh $<TARGET_FILE:gelos_cli>
         ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(gen_slt PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# Laughter from a trained corpus (the engine_corpus fixture): lengths, -r,
# label times, oscillations counted with annotate's detector, blinks, the
# face against the neutral face, errors; gelos generate's files and exit
# codes; the neutral-file fuzz target on the corpus's clean/neutral.json.
add_executable(test_laugh test_laugh.c)
gelos_target_setup(test_laugh)
target_include_directories(test_laugh PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_laugh PRIVATE GELOS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  GELOS_SHARED_DATA="${GELOS_SHARED_DATA}")
target_link_libraries(test_laugh PRIVATE gelos::hmm gelos::annotate gelos::io m)
add_test(NAME test_laugh COMMAND test_laugh ${_ec}/corpus)
add_test(NAME laugh_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/laugh_cli.sh $<TARGET_FILE:gelos_cli>
         $<TARGET_FILE:test_laugh> ${_ec}/corpus ${CMAKE_CURRENT_BINARY_DIR}/tmp/laugh_cli)
add_executable(fuzz_smoke_neutral fuzz_smoke.c ${PROJECT_SOURCE_DIR}/fuzz/fuzz_neutral.c)
gelos_target_setup(fuzz_smoke_neutral)
target_link_libraries(fuzz_smoke_neutral PRIVATE gelos::io)
add_test(NAME fuzz_smoke_neutral COMMAND fuzz_smoke_neutral ${_ec}/corpus/clean/neutral.json)
set_tests_properties(test_laugh laugh_cli fuzz_smoke_neutral PROPERTIES
  FIXTURES_REQUIRED engine_corpus SKIP_RETURN_CODE 77)

# serve/: the Modbus TCP server. test_serve checks the encoding and, on a
# small corpus (fixture), every published register against a second take
# replayer; the peers (Debian mbpoll, python3-pymodbus; skipped, 77, when
# absent) talk to `gelos serve --port 0` on 127.0.0.1.
set(_sv ${CMAKE_CURRENT_BINARY_DIR}/tmp/serve)
add_test(NAME serve_corpus COMMAND sh -c "rm -rf '${_sv}' && '$<TARGET_FILE:gelos_cli>' synth --preset small --seed 3 --no-audio -n 3 -o '${_sv}/raw' > /dev/null && '$<TARGET_FILE:gelos_cli>' ingest '${_sv}/raw' -o '${_sv}/corpus' > /dev/null")
set_tests_properties(serve_corpus PROPERTIES FIXTURES_SETUP serve_corpus)
gelos_test(test_serve SOURCES test_serve.c LIBS gelos::serve PkgConfig::MODBUS Threads::Threads m)
add_test(NAME test_serve_corpus COMMAND test_serve ${_sv}/corpus)
add_test(NAME serve_mbpoll COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/serve_mbpoll.sh
         $<TARGET_FILE:gelos_cli> ${_sv}/corpus ${CMAKE_CURRENT_BINARY_DIR}/tmp)
if(GELOS_PYTHON3)
  add_test(NAME serve_pymodbus COMMAND ${GELOS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/serve_pymodbus.py
           $<TARGET_FILE:gelos_cli> ${_sv}/corpus)
  set_tests_properties(serve_pymodbus PROPERTIES FIXTURES_REQUIRED serve_corpus
                       SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL ON)
endif()
set_tests_properties(test_serve_corpus serve_mbpoll PROPERTIES FIXTURES_REQUIRED serve_corpus
                     SKIP_RETURN_CODE 77 TIMEOUT 120)
# serve's usage errors (exit 2, their messages) and its start and stop lines.
add_test(NAME serve_usage COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/serve_usage.sh
         $<TARGET_FILE:gelos_cli> ${_sv}/corpus ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(serve_usage PROPERTIES FIXTURES_REQUIRED serve_corpus TIMEOUT 120)
# The generator on the trained engine_corpus against the laugh gelos
# generate writes with the same parameters (test_serve sends them).
set(_sg ${CMAKE_CURRENT_BINARY_DIR}/tmp/serve_gen)
add_test(NAME test_serve_models COMMAND sh -c "rm -rf '${_sg}' && mkdir -p '${_sg}' && '$<TARGET_FILE:gelos_cli>' generate '${_ec}/corpus' --face C-B-C --oscillations 2 --speed 0.8 --seed 42 --head-frame-out '${_sg}/head.c3d' -o '${_sg}/laugh.c3d' > /dev/null && '$<TARGET_FILE:test_serve>' '${_sv}/corpus' '${_ec}/corpus' '${_sg}/head.c3d'")
set_tests_properties(test_serve_models PROPERTIES FIXTURES_REQUIRED "serve_corpus;engine_corpus"
                     TIMEOUT 300)

# gelos eval on the engine_corpus fixture (the pipeline ends by evaluating;
# this runs it again): the report's structure, finite numbers, intervals
# around their estimates, one take's face RMSE and PC correlations
# recomputed with numpy from the C3D files; a corpus without models or
# test takes fails with exit 1 and writes nothing.
add_test(NAME eval_cli COMMAND sh -c "'$<TARGET_FILE:gelos_cli>' eval '${_ec}/corpus' --resamples 500 > /dev/null && '${GELOS_PYTHON3}' '${CMAKE_CURRENT_SOURCE_DIR}/eval_check.py' '${_ec}/corpus' && rm -rf '${_ec}/empty' && mkdir -p '${_ec}/empty' && { '$<TARGET_FILE:gelos_cli>' eval '${_ec}/empty' 2>/dev/null; test $? -eq 1; } && test ! -e '${_ec}/empty/eval'")
set_tests_properties(eval_cli PROPERTIES FIXTURES_REQUIRED engine_corpus TIMEOUT 300
                     RESOURCE_LOCK engine_corpus_eval)
# Videos of generated laughs on the same corpus: gelos render --generated
# (MP4, and AVI without ffmpeg) and gelos eval's side-by-side video per
# test take, decoded by OpenCV with round(T * fps / 100) frames.
add_test(NAME generated_videos COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/generated_video_check.sh
         $<TARGET_FILE:gelos_cli> $<TARGET_FILE:render_probe> ${_ec}/corpus
         ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(generated_videos PROPERTIES FIXTURES_REQUIRED engine_corpus TIMEOUT 300
                     RESOURCE_LOCK engine_corpus_eval SKIP_RETURN_CODE 77)

# gelos fill changes nothing but the gaps: Motive CSV 1.23 and 1.1 and C3D
# fixtures of every encoding, and the shared real files (skipped when
# absent), through the library and through the gelos binary.
gelos_test(test_fill_patch SOURCES test_fill_patch.c LIBS gelos::clean gelos::io m)
set_tests_properties(test_fill_patch PROPERTIES FIXTURES_SETUP fill_patch_fixtures)
add_test(NAME fill_patch_cli COMMAND test_fill_patch $<TARGET_FILE:gelos_cli>)
add_test(NAME fill_patch_real COMMAND test_fill_patch --real)
add_test(NAME fill_patch_real_cli COMMAND test_fill_patch --real $<TARGET_FILE:gelos_cli>)
set_tests_properties(fill_patch_cli fill_patch_real fill_patch_real_cli PROPERTIES SKIP_RETURN_CODE 77)
# No function over 100 lines in the library and the CLI
# (tests/function_length_check.py); function_length_check_catches shows it
# fails on a long function, inside a namespace too.
if(GELOS_PYTHON3)
  add_test(NAME function_length_check
           COMMAND ${GELOS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/function_length_check.py ${PROJECT_SOURCE_DIR})
  set(_fl ${CMAKE_CURRENT_BINARY_DIR}/tmp/function_length_bad)
  add_test(NAME function_length_check_catches
           COMMAND sh -c "rm -rf '${_fl}' && mkdir -p '${_fl}' && cp -r '${PROJECT_SOURCE_DIR}/core' '${PROJECT_SOURCE_DIR}/numeric' '${PROJECT_SOURCE_DIR}/io' '${PROJECT_SOURCE_DIR}/corpus' '${PROJECT_SOURCE_DIR}/ingest' '${PROJECT_SOURCE_DIR}/clean' '${PROJECT_SOURCE_DIR}/segment' '${PROJECT_SOURCE_DIR}/annotate' '${PROJECT_SOURCE_DIR}/hmm' '${PROJECT_SOURCE_DIR}/render' '${PROJECT_SOURCE_DIR}/serve' '${PROJECT_SOURCE_DIR}/samples' '${PROJECT_SOURCE_DIR}/cli' '${_fl}/' && { printf 'int long_one(void)\\n{\\n'; i=0; while [ $i -lt 120 ]; do echo '    ;'; i=$((i+1)); done; printf '    return 0;\\n}\\n'; } >> '${_fl}/core/status.c' && { printf 'namespace\\n{\\nint long_two()\\n{\\n'; i=0; while [ $i -lt 120 ]; do echo '    ;'; i=$((i+1)); done; printf '    return 0;\\n}\\n} // namespace\\n'; } >> '${_fl}/render/cv_adapter.cc' && out=$('${GELOS_PYTHON3}' '${CMAKE_CURRENT_SOURCE_DIR}/function_length_check.py' '${_fl}'); rc=$?; echo \"$out\"; [ $rc = 1 ] && echo \"$out\" | grep -q 'core/status.c:[0-9]*: long_one is 123 lines' && echo \"$out\" | grep -q 'render/cv_adapter.cc:[0-9]*: long_two is 123 lines'")
endif()
