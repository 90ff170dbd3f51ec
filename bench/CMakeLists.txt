# Benchmarks run on demand, never as part of the test suite:
#   cmake --build BUILD --target bench_synth
add_custom_target(bench_synth
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_synth.sh $<TARGET_FILE:gelos_cli>
  DEPENDS gelos_cli
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  USES_TERMINAL)
