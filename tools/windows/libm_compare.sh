#!/usr/bin/env bash
# Counts, per libm function, the arguments where glibc and mingw's runtime (under wine)
# round differently, and the largest difference in ulp.
#   usage: tools/windows/libm_compare.sh      (needs gcc, x86_64-w64-mingw32-gcc, wine, python3)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
work="$(mktemp -d)"
trap 'WINEPREFIX="$work/prefix" wineserver -k 2>/dev/null || true; rm -rf "$work"' EXIT
gcc -O1 -fno-builtin -o "$work/libm" "$here/libm_compare.c" -lm
x86_64-w64-mingw32-gcc -O1 -fno-builtin -o "$work/libm.exe" "$here/libm_compare.c"
"$work/libm" "$work/linux.f64"
(cd "$work" && WINEPREFIX="$work/prefix" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml=" wine libm.exe win.f64)
python3 - "$work" <<'PY'
import struct
import sys
def rows(name):
    data = open(f"{sys.argv[1]}/{name}", "rb").read()
    return struct.unpack(f"<{len(data) // 8}q", data)  # the bits, as integers
a, b = rows("linux.f64"), rows("win.f64")
print("function  differing/100000  max ulp")
for i, name in enumerate("sin cos tan atan exp log pow hypot exp2 log2".split()):
    ulp = [abs(x - y) for x, y in zip(a[i::10], b[i::10])]
    print(f"{name:8s}  {sum(u != 0 for u in ulp):16d}  {max(ulp):7d}")
PY
