#!/usr/bin/env bash
# ctest `install_and_consume`: installs the build tree into a temporary prefix, then configures,
# builds and runs tests/install/consumer against it (find_package(gyrosyn), gyrosyn::synthesis).
# Usage: install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
test -x "$work/prefix/bin/gyrosyn"
test -f "$work/prefix/lib/cmake/gyrosyn/gyrosynConfig.cmake"
test -f "$work/prefix/share/gyrosyn/rotors/mbc500.toml"
cmake -S "$source/tests/install/consumer" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log"
cmake --build "$work/consumer" > "$work/build.log"
out=$("$work/consumer/consumer")
echo "$out"
grep -q "first flexible mode 1042" <<< "$out"
grep -q "gamma 31\." <<< "$out"
grep -q "shipped rotor mbc500_heavy" <<< "$out"
# The installed executable runs and knows its commands.
"$work/prefix/bin/gyrosyn" --help | grep -q synth
echo "install_and_consume: ok"
