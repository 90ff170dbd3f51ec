# One installable shared library, libgelos, made of every folder's library.
get_property(_gelos_libs GLOBAL PROPERTY GELOS_LIBRARIES)
set(_gelos_objects "")
foreach(lib IN LISTS _gelos_libs)
  list(APPEND _gelos_objects $<TARGET_OBJECTS:${lib}>)
endforeach()
add_library(gelos SHARED cmake/gelos_shared.c ${_gelos_objects})
add_library(gelos::gelos ALIAS gelos)
gelos_target_setup(gelos)
# The folder libraries' objects are built once and reused here; their
# third-party dependencies come along as private link items.
foreach(lib IN LISTS _gelos_libs)
  get_target_property(_deps ${lib} LINK_LIBRARIES)
  foreach(dep IN LISTS _deps)
    if(dep AND NOT dep MATCHES "^gelos::" AND NOT dep MATCHES "^gelos_[a-z]+$")
      target_link_libraries(gelos PRIVATE ${dep})
    elseif(dep MATCHES "^gelos_dep_")
      target_link_libraries(gelos PRIVATE ${dep})
    endif()
  endforeach()
endforeach()
set_target_properties(gelos PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(gelos INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/gelos>)

set(_gelos_headers "")
foreach(lib IN LISTS _gelos_libs)
  get_target_property(_h ${lib} PUBLIC_HEADER)
  get_target_property(_d ${lib} SOURCE_DIR)
  if(_h)
    foreach(h IN LISTS _h)
      list(APPEND _gelos_headers ${_d}/${h})
    endforeach()
  endif()
endforeach()

install(TARGETS gelos EXPORT gelosTargets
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

file(RELATIVE_PATH GELOS_PC_RELPREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" GELOS_PC_RELPREFIX "${GELOS_PC_RELPREFIX}")
configure_file(cmake/gelos.pc.in ${CMAKE_CURRENT_BINARY_DIR}/gelos.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gelos.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
