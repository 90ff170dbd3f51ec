# One executable per module. Real-file tests read ../shared/data in place and
# exit 77 (reported as skipped) when it is absent.
get_filename_component(GELOS_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)

function(gelos_test name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  gelos_target_setup(${name})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    GELOS_SHARED_DATA="${GELOS_SHARED_DATA}"
    GELOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GELOS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  target_link_libraries(${name} PRIVATE ${A_LIBS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
endfunction()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

gelos_test(test_core SOURCES test_core.c LIBS gelos::core)
gelos_test(test_json SOURCES test_json.c LIBS gelos::io)
gelos_test(test_ingest SOURCES test_ingest.c LIBS gelos::ingest)
gelos_test(test_roundtrip SOURCES test_roundtrip.c LIBS gelos::synth)

add_test(NAME test_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp)
string(REPLACE ";" " " _san "${GELOS_SAN_FLAGS}")
add_test(NAME test_install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${PROJECT_BINARY_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/tmp ${PROJECT_VERSION} "${_san}")
gelos_test(test_text SOURCES test_text.c LIBS gelos::core)
gelos_test(test_c3d SOURCES test_c3d.c LIBS gelos::io)
gelos_test(test_c3d_corrupt SOURCES test_c3d_corrupt.c LIBS gelos::io)
gelos_test(test_motive SOURCES test_motive.c LIBS gelos::io)

# Synthetic corpus and its formats. synth_check runs the full preset (about
# 1 GB written, then removed) and checks it with numpy; it needs Debian's
# python3-numpy and is reported as skipped without it.
gelos_test(test_wav_htk SOURCES test_wav_htk.c LIBS gelos::io)
gelos_test(test_synth SOURCES test_synth.c LIBS gelos::synth)
find_program(GELOS_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(GELOS_PYTHON3 python3)
if(GELOS_PYTHON3)
  add_test(NAME synth_check
           COMMAND ${GELOS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/synth_check.py
                   $<TARGET_FILE:gelos_cli> ${CMAKE_CURRENT_BINARY_DIR}/tmp --preset full)
  set_tests_properties(synth_check PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
