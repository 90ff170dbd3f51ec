# libFuzzer targets (configure with clang and -DGELOS_FUZZ=ON). Each reads
# one input through a reader's memory door.
function(gelos_fuzzer name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
gelos_fuzzer(fuzz_motive SOURCES fuzz_motive.c LIBS gelos::io)
gelos_fuzzer(fuzz_c3d SOURCES fuzz_c3d.c LIBS gelos::io)
foreach(f textgrid eaf htk_lab htkparam pca wav json hts_win)
  gelos_fuzzer(fuzz_${f} SOURCES fuzz_${f}.c LIBS gelos::io)
endforeach()
gelos_fuzzer(fuzz_markerset SOURCES fuzz_markerset.c LIBS gelos::ingest)
