#!/usr/bin/env bash
# `cmake --install` puts the library, headers, gelos, gelos.pc and the CMake
# package in place, and a program builds against each of them.
# Usage: test_install.sh BUILD_DIR TMPDIR VERSION "SANITIZER FLAGS"
set -eu
build=$1; tmp=$2/install; version=$3; san=${4:-}
rm -rf "$tmp"; mkdir -p "$tmp"
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
p=$tmp/prefix
for f in bin/gelos include/gelos/gelos_core.h include/gelos/gelos_take.h include/gelos/gelos_c3d.h \
         include/gelos/gelos_motive.h lib/pkgconfig/gelos.pc lib/cmake/gelos/gelosConfig.cmake; do
  [ -e "$p/$f" ] || { echo "missing after install: $f"; exit 1; }
done
ls "$p"/lib/libgelos.so* > /dev/null
"$p/bin/gelos" --version | grep -qx "gelos $version" || { echo "gelos --version is not $version"; exit 1; }
cat > "$tmp/prog.c" <<'C'
#include <stdio.h>
#include <string.h>
#include "gelos_take.h"
int main(void)
{
    gelos_take t;
    gelos_diag d;
    gelos_diag_init(&d);
    if (gelos_take_alloc(&t, 10, 2, 1) != GELOS_OK)
        return 1;
    t.rate = 100;
    gelos_take_set_marker_name(&t, 0, "A");
    gelos_take_set_marker_name(&t, 1, "B");
    int ok = gelos_take_validate(&t, &d) == GELOS_OK;
    gelos_take_free(&t);
    printf("%s %s\n", gelos_version(), ok ? "ok" : "invalid");
    return ok ? 0 : 1;
}
C
# pkg-config
PKG_CONFIG_PATH=$p/lib/pkgconfig cc $san "$tmp/prog.c" -o "$tmp/prog_pc" \
  $(PKG_CONFIG_PATH=$p/lib/pkgconfig pkg-config --cflags --libs gelos) -Wl,-rpath,"$p/lib"
"$tmp/prog_pc" | grep -q "$version ok"
# CMake package
mkdir -p "$tmp/cm"
cat > "$tmp/cm/CMakeLists.txt" <<CM
cmake_minimum_required(VERSION 3.25)
project(use_gelos C)
find_package(gelos $version REQUIRED)
add_executable(prog ../prog.c)
target_compile_options(prog PRIVATE $san)
target_link_options(prog PRIVATE $san)
target_link_libraries(prog gelos::gelos)
CM
cmake -S "$tmp/cm" -B "$tmp/cm/build" -DCMAKE_PREFIX_PATH="$p" > "$tmp/cm.log"
cmake --build "$tmp/cm/build" > "$tmp/cm-build.log"
"$tmp/cm/build/prog" | grep -q "$version ok"
echo "test_install: 1 passed, 0 failed"
