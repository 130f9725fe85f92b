#!/usr/bin/env bash
# The first README command: install, build, run the default job, draw its figure.
# Leaves results/demo.h5 and results/demo.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --target hopstab
./build/apps/hopstab run jobs/demo.ini --output results/demo.h5 "$@" || {
  rc=$?
  # An existing demo.h5 of the same job is resumed; of another job (e.g. after editing
  # jobs/demo.ini) it is refused with exit 4: start over explicitly.
  [ $rc -eq 4 ] && echo "demo: results/demo.h5 holds another job; rerun with --restart or remove it" >&2
  exit $rc
}
/usr/bin/python3 scripts/figures.py results/demo.h5 -o results/demo.png
echo "demo: wrote results/demo.h5 and results/demo.png"
