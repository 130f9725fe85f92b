#!/usr/bin/env bash
# Every C and C++ source and header is formatted by the committed .clang-format (STYLE.md). Fails
# listing the files clang-format would change; exit 77 (skipped, printed) without clang-format.
set -uo pipefail
cd "$(dirname "$0")/../.."
command -v clang-format >/dev/null || { echo "clang-format not installed: skipped"; exit 77; }
bad=()
while IFS= read -r f; do
  clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done < <(git ls-files '*.c' '*.cpp' '*.hpp' 2>/dev/null || find lib apps tests bench -name '*.[ch]pp' -o -name '*.c')
if [ ${#bad[@]} -gt 0 ]; then
  echo "not clang-formatted (run: clang-format -i FILE):"
  printf '  %s\n' "${bad[@]}"
  exit 1
fi
echo "all C++ files clang-formatted"
