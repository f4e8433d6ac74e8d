#!/usr/bin/env bash
# Cross-compile the firmware core for Xtensa with Debian's gcc-xtensa-lx106 +
# picolibc (an ESP8266-class core: the Xtensa toolchain available offline) and
# print its size. Usage: firmware/xtensa/build.sh BUILD_DIR MAVLINK_DIR
#
# Objects, not a linked image: linking for the lx106 needs its board linker
# script (literal placement), which PlatformIO's ESP32 toolchain brings for the
# real build. Sizes are therefore before link-time garbage collection (an upper
# bound); the lx106 has no FPU, so float maths is soft-float calls here, while
# the ESP32's LX6 has one.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
fw="$(dirname "$here")"
out="${1:?build dir}"
mav="${2:?generated MAVLink headers dir}"
mkdir -p "$out"
CXX=xtensa-lx106-elf-g++
flags=(--specs=/usr/lib/xtensa-lx106-elf/picolibc.specs -Os -std=gnu++17 -fno-exceptions -fno-rtti
       -fno-threadsafe-statics -ffunction-sections -fdata-sections -mlongcalls -Wall -Wextra -Werror)
incs=()
for d in "$fw"/lib/*/src; do incs+=(-I "$d"); done
incs+=(-isystem "$mav" -isystem "$mav/asv")
objs=()
for src in "$fw"/lib/*/src/*.cpp; do
  obj="$out/$(basename "${src%.cpp}").o"
  "$CXX" "${flags[@]}" "${incs[@]}" -c "$src" -o "$obj"
  objs+=("$obj")
done
# The image's main (an inert HAL) must compile too: it is what a board links.
"$CXX" "${flags[@]}" "${incs[@]}" -c "$here/image_main.cpp" -o "$out/image_main.o"
xtensa-lx106-elf-size -t "${objs[@]}"
