#!/usr/bin/env bash
# tests/abi/run.sh: compile tests/abi/drive_abi.c against the rust-dem C ABI
# and run it. Needs the release library: cd <repo> && cargo build --release -p rust-dem
# Writes nothing inside the repository: the program and its case live in a
# temporary directory removed on exit. Exit status: that of drive_abi.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
lib="$repo/target/release"

if [[ ! -f "$lib/librust_dem.so" ]]; then
    echo "FAIL: $lib/librust_dem.so not found; build it with: cd $repo && cargo build --release -p rust-dem" >&2
    exit 1
fi

tmp="$(mktemp -d "${TMPDIR:-/tmp}/rdem-abi.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

gcc -std=c11 -Wall -Wextra -Werror -O1 -g \
    -I"$repo/rust-dem/include" "$here/drive_abi.c" -o "$tmp/drive_abi" \
    -L"$lib" -lrust_dem -Wl,-rpath,"$lib" -lm

"$tmp/drive_abi" "$tmp"
