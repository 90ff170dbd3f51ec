#!/usr/bin/env bash
# The gelos-io component alone (core, io, ingest): a program built against
# gelos-io.pc and one built with find_package(gelos COMPONENTS io) write a
# take as C3D, read it back and load a marker set, and neither the program
# nor libgelos-io.so needs a C++ runtime, OpenCV, Ceres, FLANN or libmodbus
# (the libraries each needs, followed from its ELF NEEDED entries; the
# sanitizer runtimes and what they need are not gelos's, so they are not
# followed).
# Usage: test_install_io.sh BUILD_DIR TMPDIR VERSION "SANITIZER FLAGS"
set -eu
build=$1; tmp=$2/install_io; version=$3; san=${4:-}
command -v readelf > /dev/null || { echo "test_install_io: no readelf (Debian binutils)"; exit 77; }
rm -rf "$tmp"; mkdir -p "$tmp"
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
p=$tmp/prefix
for f in lib/pkgconfig/gelos-io.pc lib/pkgconfig/gelos-clean.pc lib/pkgconfig/gelos-render.pc \
         lib/pkgconfig/gelos.pc include/gelos/gelos_c3d.h include/gelos/gelos_markerset.h; do
  [ -e "$p/$f" ] || { echo "missing after install: $f"; exit 1; }
done
ls "$p"/lib/libgelos-io.so* > /dev/null
cat > "$tmp/prog.c" <<'C'
#include <stdio.h>
#include <string.h>
#include "gelos_c3d.h"
#include "gelos_markerset.h"
int main(int argc, char **argv)
{
    gelos_take t, back;
    gelos_markerset ms;
    gelos_diag d;
    size_t f;
    int ok;
    gelos_diag_init(&d);
    if (argc != 2 || gelos_take_alloc(&t, 10, 1, 0) != GELOS_OK)
        return 1;
    t.rate = 100;
    gelos_take_set_marker_name(&t, 0, "Nose");
    for (f = 0; f < 10; f++) {
        t.xyz[3 * f] = (double)f;
        t.xyz[3 * f + 1] = 2;
        t.xyz[3 * f + 2] = 3;
        t.mask[f] = 1;
    }
    memset(&ms, 0, sizeof ms);
    ok = gelos_c3d_write_take_path(argv[1], &t, &d) == GELOS_OK &&
         gelos_c3d_load_take(argv[1], &back, &d) == GELOS_OK && back.n_frames == 10 &&
         back.xyz[3 * 9] == 9 && gelos_markerset_load("avlasyn33", &ms, &d) == GELOS_OK;
    if (!ok)
        fprintf(stderr, "%s\n", d.message);
    else
        gelos_take_free(&back);
    gelos_markerset_free(&ms);
    gelos_take_free(&t);
    printf("%s %s\n", gelos_version(), ok ? "ok" : "failed");
    return ok ? 0 : 1;
}
C

# The libraries a file needs, by name, followed through the ELF NEEDED
# entries of each (resolved where ldd resolves them), the sanitizer
# runtimes not followed.
needs() {
  local todo=("$1") seen=" " file name path
  while [ ${#todo[@]} -gt 0 ]; do
    file=${todo[0]}; todo=("${todo[@]:1}")
    for name in $(readelf -d "$file" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
      case "$seen" in *" $name "*) continue ;; esac
      seen="$seen$name "
      echo "$name"
      case "$name" in libasan* | libubsan* | libtsan* | liblsan*) continue ;; esac
      path=$(ldd "$1" | awk -v n="$name" '$1 == n && $3 ~ /^\// {print $3}')
      [ -n "$path" ] && todo+=("$path")
    done
  done
}
check_c_only() {
  local what=$1 bad
  bad=$(needs "$what" | grep -E '^(libstdc\+\+|libopencv|libceres|libflann|libmodbus|libgelos\.so|libgelos-(clean|render))' || true)
  if [ -n "$bad" ]; then
    echo "$what needs: $bad"
    exit 1
  fi
}

# pkg-config, gelos-io alone
PKG_CONFIG_PATH=$p/lib/pkgconfig pkg-config --exists gelos-io || { echo "no gelos-io.pc"; exit 1; }
[ "$(PKG_CONFIG_PATH=$p/lib/pkgconfig pkg-config --modversion gelos-io)" = "$version" ] ||
  { echo "gelos-io.pc is not version $version"; exit 1; }
PKG_CONFIG_PATH=$p/lib/pkgconfig pkg-config --libs gelos-io | grep -q -- '-lgelos-io' ||
  { echo "gelos-io.pc does not link -lgelos-io"; exit 1; }
if PKG_CONFIG_PATH=$p/lib/pkgconfig pkg-config --libs gelos-io | grep -q -- '-lgelos '; then
  echo "gelos-io.pc links the whole of gelos"; exit 1
fi
cc $san "$tmp/prog.c" -o "$tmp/prog_pc" \
  $(PKG_CONFIG_PATH=$p/lib/pkgconfig pkg-config --cflags --libs gelos-io) -Wl,-rpath,"$p/lib"
"$tmp/prog_pc" "$tmp/take_pc.c3d" | grep -q "$version ok"
check_c_only "$tmp/prog_pc"
check_c_only "$(ls "$p"/lib/libgelos-io.so.*.* | head -1)"
# the check can fail: render's OpenCV module (loaded by libgelos-render on
# first use) needs OpenCV and a C++ runtime
[ -f "$p/lib/gelos/gelos-opencv.so" ] || { echo "lib/gelos/gelos-opencv.so is not installed"; exit 1; }
if needs "$p/lib/gelos/gelos-opencv.so" | grep -qE '^libopencv'; then :; else
  echo "gelos-opencv.so does not seem to need OpenCV: the check sees nothing"; exit 1
fi

# CMake component io
mkdir -p "$tmp/cm"
cat > "$tmp/cm/CMakeLists.txt" <<CM
cmake_minimum_required(VERSION 3.25)
project(use_gelos_io C)
find_package(gelos $version REQUIRED COMPONENTS io)
add_executable(prog ../prog.c)
target_compile_options(prog PRIVATE $san)
target_link_options(prog PRIVATE $san)
target_link_libraries(prog gelos::gelos-io)
CM
cmake -S "$tmp/cm" -B "$tmp/cm/build" -DCMAKE_PREFIX_PATH="$p" > "$tmp/cm.log"
cmake --build "$tmp/cm/build" > "$tmp/cm-build.log"
"$tmp/cm/build/prog" "$tmp/take_cm.c3d" | grep -q "$version ok"
check_c_only "$tmp/cm/build/prog"
# an unknown component is refused
cat > "$tmp/cm/CMakeLists.txt" <<CM
cmake_minimum_required(VERSION 3.25)
project(use_gelos_none C)
find_package(gelos $version REQUIRED COMPONENTS nosuch)
CM
if cmake -S "$tmp/cm" -B "$tmp/cm/build2" -DCMAKE_PREFIX_PATH="$p" > "$tmp/cm2.log" 2>&1; then
  echo "find_package(gelos COMPONENTS nosuch) succeeded"; exit 1
fi
echo "test_install_io: 1 passed, 0 failed"
