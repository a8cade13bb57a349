#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Formats our own C++ sources (tracked *.cpp/*.h outside tests/data and
# build/) with Debian 12's clang-format-14 and the checked-in .clang-format.
#   toolchain/format.sh                  apply in place
#   toolchain/format.sh --check          list the files that differ; exit 1 if any
#   toolchain/format.sh [--check] FILE.. only these files
# clang-format-14 comes with `toolchain/setup-deps.sh host`. The version is
# pinned: another clang-format release formats the same style differently.
set -euo pipefail
cd "$(dirname "$0")/.."

check=0
if [ "${1:-}" = "--check" ]; then
  check=1
  shift
fi
cf=clang-format-14
if ! command -v "$cf" >/dev/null; then
  echo "format.sh: $cf not found; install it with toolchain/setup-deps.sh host" >&2
  exit 2
fi

files=()
if [ $# -gt 0 ]; then
  files=("$@")
else
  while IFS= read -r -d '' f; do
    files+=("$f")
  done < <(git ls-files -z -- '*.cpp' '*.h' ':!:tests/data/**' ':!:build/**')
fi
[ ${#files[@]} -gt 0 ] || exit 0

if [ $check -eq 0 ]; then
  "$cf" -i --style=file "${files[@]}"
  exit 0
fi
differ=0
for f in "${files[@]}"; do
  if ! "$cf" --style=file "$f" | cmp -s - "$f"; then
    echo "$f"
    differ=1
  fi
done
if [ $differ -ne 0 ]; then
  echo "format.sh: the files above differ from .clang-format (toolchain/format.sh to apply)" >&2
fi
exit $differ
