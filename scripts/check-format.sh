#!/usr/bin/env bash
# Fails on a C++ file of the tree that clang-format would change (.clang-format
# at the root; clang-format 14, Debian bookworm's, the version the tree is
# formatted with: another major version formats some constructs differently).
#   scripts/check-format.sh          check every tracked *.cpp, *.hpp, *.h
#   scripts/check-format.sh --fix    format them in place
set -euo pipefail
cd "$(dirname "$0")/.."
want=14
format=${CLANG_FORMAT:-clang-format}
if ! command -v "$format" >/dev/null 2>&1; then
  echo "check-format: $format not found (apt-get install clang-format)" >&2
  exit 1
fi
have=$("$format" --version | sed -E 's/.*version ([0-9]+).*/\1/')
if [ "$have" != "$want" ]; then
  echo "check-format: $format is version $have; the tree is formatted with $want (set CLANG_FORMAT=clang-format-$want)" >&2
  exit 1
fi
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h')
if [ "${1:-}" = "--fix" ]; then
  "$format" -i "${files[@]}"
  echo "check-format: formatted ${#files[@]} files"
  exit 0
fi
report=$(mktemp)
trap 'rm -f "$report"' EXIT
if ! "$format" --dry-run --Werror "${files[@]}" 2> "$report"; then
  grep -E '^[^ ].*: (warning|error):' "$report" | sed -E 's/:[0-9]+:[0-9]+: .*//' | sort -u | sed 's/^/  unformatted: /' >&2
  echo "check-format: run scripts/check-format.sh --fix" >&2
  exit 1
fi
echo "check-format: ${#files[@]} files formatted"
