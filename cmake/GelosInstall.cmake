# Installed components, following DESIGN's arrows, each a shared library
# made of its folders' objects, with a pkg-config file and a CMake target:
#   gelos-io      core, numeric, io, ingest: C only, at most LAPACK beside libc
#                 and libm
#   gelos-clean   clean (Ceres behind its adapter, FLANN), on gelos-io
#   gelos-render  render (OpenCV behind its adapter, the module
#                 LIBDIR/gelos/gelos-opencv.so it loads on first use), on gelos-io
#   gelos         the rest (corpus, segment, annotate, hmm, serve, synth), on
#                 gelos-io; its pkg-config file and CMake target bring the
#                 other three, so a program that wants the whole suite names
#                 only gelos.
set(GELOS_COMPONENT_io core numeric io ingest)
set(GELOS_COMPONENT_clean clean)
set(GELOS_COMPONENT_render render)
set(GELOS_COMPONENT_stages corpus segment annotate hmm serve synth)
set(_gelos_names io clean render stages)
set(_gelos_lib_io gelos-io)
set(_gelos_lib_clean gelos-clean)
set(_gelos_lib_render gelos-render)
set(_gelos_lib_stages gelos)

# Every folder library is in exactly one component.
get_property(_gelos_libs GLOBAL PROPERTY GELOS_LIBRARIES)
foreach(lib IN LISTS _gelos_libs)
  set(_in 0)
  foreach(c IN LISTS _gelos_names)
    foreach(f IN LISTS GELOS_COMPONENT_${c})
      if(lib STREQUAL "gelos_${f}")
        set(_in 1)
      endif()
    endforeach()
  endforeach()
  if(NOT _in)
    message(FATAL_ERROR "gelos: library ${lib} is in no installed component (cmake/GelosInstall.cmake)")
  endif()
endforeach()

set(_gelos_headers "")
foreach(c IN LISTS _gelos_names)
  set(_t ${_gelos_lib_${c}})
  set(_objects "")
  foreach(f IN LISTS GELOS_COMPONENT_${c})
    list(APPEND _objects $<TARGET_OBJECTS:gelos_${f}>)
  endforeach()
  add_library(${_t} SHARED cmake/gelos_shared.c ${_objects})
  add_library(gelos::${_t} ALIAS ${_t})
  gelos_target_setup(${_t})
  set_target_properties(${_t} PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  # a component that calls a function of no component below it fails here, not in its users
  target_link_options(${_t} PRIVATE LINKER:--no-undefined)
  target_include_directories(${_t} INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/gelos>)
  if(NOT c STREQUAL "io")
    target_link_libraries(${_t} PUBLIC gelos-io)
  endif()
  # The folder libraries' objects are built once and reused here; their
  # third-party dependencies come along as private link items.
  foreach(f IN LISTS GELOS_COMPONENT_${c})
    get_target_property(_deps gelos_${f} LINK_LIBRARIES)
    foreach(dep IN LISTS _deps)
      if(dep AND NOT dep MATCHES "^gelos::" AND NOT dep MATCHES "^gelos_[a-z]+$")
        target_link_libraries(${_t} PRIVATE ${dep})
      elseif(dep MATCHES "^gelos_dep_")
        target_link_libraries(${_t} PRIVATE ${dep})
      endif()
    endforeach()
    get_target_property(_h gelos_${f} PUBLIC_HEADER)
    get_target_property(_d gelos_${f} SOURCE_DIR)
    if(_h)
      foreach(h IN LISTS _h)
        list(APPEND _gelos_headers ${_d}/${h})
      endforeach()
    endif()
  endforeach()
endforeach()
# gelos::gelos is the whole suite for its users
target_link_libraries(gelos INTERFACE gelos-clean gelos-render)

install(TARGETS gelos-io gelos-clean gelos-render gelos EXPORT gelosTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${_gelos_headers} DESTINATION ${GELOS_INSTALL_INCLUDEDIR})
install(TARGETS gelos_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT gelosTargets NAMESPACE gelos:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gelos)

include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/gelosConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/gelosConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gelos)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gelosConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gelosConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/gelosConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gelos)

# pkg-config files: one per component; the private libraries of gelos-io
# are the C ones it links (libm, LAPACK).
file(RELATIVE_PATH GELOS_PC_RELPREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" GELOS_PC_RELPREFIX "${GELOS_PC_RELPREFIX}")
foreach(c IN LISTS _gelos_names)
  set(GELOS_PC_NAME ${_gelos_lib_${c}})
  set(GELOS_PC_LIB ${_gelos_lib_${c}})
  if(c STREQUAL "io")
    set(GELOS_PC_DESCRIPTION "gelos core, numeric, io and ingest: takes, capture and corpus formats (C only)")
    set(GELOS_PC_REQUIRES "")
  elseif(c STREQUAL "clean")
    set(GELOS_PC_DESCRIPTION "gelos clean: gap filling, spikes, swaps, neutral face")
    set(GELOS_PC_REQUIRES "gelos-io = ${PROJECT_VERSION}")
  elseif(c STREQUAL "render")
    set(GELOS_PC_DESCRIPTION "gelos render: pictures and videos")
    set(GELOS_PC_REQUIRES "gelos-io = ${PROJECT_VERSION}")
  else()
    set(GELOS_PC_DESCRIPTION "${PROJECT_DESCRIPTION}")
    set(GELOS_PC_REQUIRES "gelos-io = ${PROJECT_VERSION}, gelos-clean = ${PROJECT_VERSION}, gelos-render = ${PROJECT_VERSION}")
  endif()
  configure_file(cmake/gelos.pc.in ${CMAKE_CURRENT_BINARY_DIR}/${GELOS_PC_NAME}.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${GELOS_PC_NAME}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()
