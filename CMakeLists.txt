cmake_minimum_required(VERSION 3.25)
project(gelos VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Laughter motion-capture corpora and HMM-based laughter synthesis")

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_VISIBILITY_PRESET hidden)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(GELOS_WERROR     "Treat warnings as errors (CI)" OFF)
option(GELOS_SANITIZE   "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GELOS_FUZZ       "Build libFuzzer targets (needs clang)" OFF)
option(GELOS_BUILD_TESTS "Build the test suite" ON)

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GelosWarnings)
include(GelosDeps)

# Every library folder exposes its headers from its own directory; installed
# headers all land in include/gelos/.
set(GELOS_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/gelos)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(ingest)
add_subdirectory(clean)
add_subdirectory(segment)
add_subdirectory(annotate)
add_subdirectory(hmm)
add_subdirectory(render)
add_subdirectory(serve)
add_subdirectory(samples)
add_subdirectory(cli)
add_subdirectory(bench)

if(GELOS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GELOS_FUZZ)
  add_subdirectory(fuzz)
endif()

include(GelosInstall)
