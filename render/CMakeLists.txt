# render/: pictures and videos through OpenCV (one C++ adapter file).
add_library(gelos_render INTERFACE)
target_link_libraries(gelos_render INTERFACE gelos::io ${OpenCV_LIBS})
