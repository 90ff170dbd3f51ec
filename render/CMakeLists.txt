# render/: pictures and videos. cv_adapter.cc is the only file that includes
# OpenCV; the rest is C over its canvas API. MP4 and WebM go through the
# ffmpeg program found on PATH at run time (ffmpeg.c), not a linked library.
gelos_library(render
  SOURCES cv_adapter.cc plot.c figure.c face.c mesh.c faces.c video.c ffmpeg.c
  PUBLIC_HEADERS gelos_render.h
  DEPS gelos::io
  PRIVATE_DEPS ${OpenCV_LIBS})
target_include_directories(gelos_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
