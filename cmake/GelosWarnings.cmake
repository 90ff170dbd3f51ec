# Warnings and sanitizers, applied per target through gelos_target_setup().
set(GELOS_C_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes
    -Wmissing-prototypes -Wformat=2 -Wvla -Wno-unused-parameter)
set(GELOS_CXX_WARNINGS -Wall -Wextra -Wshadow -Wformat=2 -Wno-unused-parameter)
if(GELOS_WERROR)
  list(APPEND GELOS_C_WARNINGS -Werror)
  list(APPEND GELOS_CXX_WARNINGS -Werror)
endif()

set(GELOS_SAN_FLAGS "")
if(GELOS_SANITIZE)
  set(GELOS_SAN_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=undefined)
  add_compile_options(${GELOS_SAN_FLAGS})
  add_link_options(${GELOS_SAN_FLAGS})
endif()
if(GELOS_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GELOS_FUZZ needs clang: configure with -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

function(gelos_target_setup target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:C>:${GELOS_C_WARNINGS}>
    $<$<COMPILE_LANGUAGE:CXX>:${GELOS_CXX_WARNINGS}>)
  target_compile_definitions(${target} PRIVATE _POSIX_C_SOURCE=200809L)
endfunction()

# gelos_library(NAME SOURCES... [PUBLIC_HEADERS h...] [DEPS t...])
# One library per folder. Headers in the folder are the public interface.
function(gelos_library name)
  cmake_parse_arguments(A "" "" "SOURCES;PUBLIC_HEADERS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(gelos_${name} STATIC ${A_SOURCES})
  add_library(gelos::${name} ALIAS gelos_${name})
  gelos_target_setup(gelos_${name})
  target_include_directories(gelos_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/gelos>)
  target_compile_definitions(gelos_${name} PRIVATE GELOS_BUILDING=1)
  if(A_DEPS)
    target_link_libraries(gelos_${name} PUBLIC ${A_DEPS})
  endif()
  if(A_PRIVATE_DEPS)
    target_link_libraries(gelos_${name} PRIVATE ${A_PRIVATE_DEPS})
  endif()
  set_target_properties(gelos_${name} PROPERTIES
    PUBLIC_HEADER "${A_PUBLIC_HEADERS}" EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY GELOS_LIBRARIES gelos_${name})
endfunction()
