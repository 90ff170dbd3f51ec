# render/: pictures (and later videos) through OpenCV. cv_adapter.cc is the
# only file that includes OpenCV; the rest is C over its canvas API.
gelos_library(render
  SOURCES cv_adapter.cc plot.c face.c
  PUBLIC_HEADERS gelos_render.h
  DEPS gelos::io
  PRIVATE_DEPS ${OpenCV_LIBS})
target_include_directories(gelos_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
