# render/: pictures and videos. cv_adapter.cc is the only file that includes
# OpenCV; it is built as the module gelos-opencv.so, which cv_loader.c
# loads the first time a canvas is made (cv_backend.h), so that programs
# that draw nothing never load OpenCV's closure. The rest is C over the
# canvas API. MP4 and WebM go through the ffmpeg program found on PATH at
# run time (ffmpeg.c), not a linked library.
gelos_library(render
  SOURCES cv_loader.c plot.c figure.c face.c mesh.c faces.c video.c ffmpeg.c
  PUBLIC_HEADERS gelos_render.h
  DEPS gelos::io
  PRIVATE_DEPS ${CMAKE_DL_LIBS} m)

add_library(gelos_opencv MODULE cv_adapter.cc cv_host.c)
gelos_target_setup(gelos_opencv)
set_target_properties(gelos_opencv PROPERTIES PREFIX "" OUTPUT_NAME gelos-opencv
  C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden)
target_include_directories(gelos_opencv PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
  $<TARGET_PROPERTY:gelos_io,INTERFACE_INCLUDE_DIRECTORIES>)
target_include_directories(gelos_opencv SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(gelos_opencv PRIVATE ${OpenCV_LIBS})
target_link_options(gelos_opencv PRIVATE
  "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/gelos-opencv.map" "LINKER:--no-undefined")
target_compile_definitions(gelos_render PRIVATE
  GELOS_CV_BUILD_PATH="$<TARGET_FILE:gelos_opencv>"
  GELOS_CV_BUILD_ROOT="${PROJECT_BINARY_DIR}"
  GELOS_CV_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBDIR}/gelos/gelos-opencv.so")
add_dependencies(gelos_render gelos_opencv)
install(TARGETS gelos_opencv LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/gelos)
