# serve/: Modbus TCP server for live generation (libmodbus).
add_library(gelos_serve INTERFACE)
target_link_libraries(gelos_serve INTERFACE gelos::io PkgConfig::MODBUS)
