#!/usr/bin/env bash
# The shipped binary on a CPU without AVX-512: nothing compiled for an ISA may run before main
# (no static initialisers in the per-ISA objects), and under valgrind, whose virtual CPU has
# AVX2 but no AVX-512, `--isa auto` must pick avx2 and render.
#
# Under AddressSanitizer (the asan preset) GCC gives every instrumented object one constructor of
# its own, _sub_I_00099_N in section .init_array.00099 (priority 99, reserved for the sanitizers),
# which registers the object's globals with the ASan runtime and runs none of the object's ISA
# code. In an object that calls __asan_init, exactly those entries are allowed; anything else in
# an .init_array* or .ctors* section fails (a constructor of reserved priority 99 would be folded
# into the sanitizer's own; GCC warns about those priorities, which only the implementation may use). ASan and valgrind do not mix, so on instrumented
# objects the valgrind part is skipped (exit 77, ctest's SKIP_RETURN_CODE for this test).
set -euo pipefail
exe=$1; shift
instrumented=0
for obj in "$@"; do
  sanitizer_ctors=0
  symbols=$(nm "$obj")  # whole, not piped into grep -q: with pipefail an early exit would fail nm
  if grep -q ' U __asan_init$' <<<"$symbols"; then
    instrumented=1
    sanitizer_ctors=$(grep -cE ' t _sub_I_00099_[0-9]+$' <<<"$symbols" || true)
  fi
  while read -r section size; do
    if [[ $section == .init_array.00099 && $sanitizer_ctors -gt 0 && $((16#$size)) -eq $((8 * sanitizer_ctors)) ]]; then
      continue  # the sanitizer's module constructors, one 8-byte entry each
    fi
    echo "FAIL: $obj has static initialisers ($section): code for its ISA would run at start-up" >&2
    exit 1
  done < <(objdump -h "$obj" | awk '$2 ~ /^\.(init_array|ctors)/ { print $2, $3 }')
done
echo "no static initialisers in the per-ISA objects$([[ $instrumented == 1 ]] && echo ' (sanitizer module constructors aside)')"
if [[ $instrumented == 1 ]]; then
  echo "SKIP: the valgrind part: the objects are built with AddressSanitizer, which does not run under valgrind"
  exit 77
fi
if command -v valgrind >/dev/null; then
  out=$(valgrind -q --error-exitcode=3 "$exe" --version)
  echo "$out"
  grep -q "auto picks avx2" <<<"$out" || { echo "FAIL: expected auto to pick avx2 under valgrind" >&2; exit 1; }
  tmp=$(mktemp -d)
  valgrind -q --error-exitcode=3 "$exe" render scenes/assignment/05_shadows.json --width 24 --height 18 \
    --samples 1 -o "$tmp/p.png" --quiet --threads 1
  test -s "$tmp/p.png"
  rm -rf "$tmp"
else
  echo "valgrind not installed: only the static-initialiser check ran"
fi
