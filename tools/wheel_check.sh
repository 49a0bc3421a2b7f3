#!/bin/sh
# The package as a user without a checkout gets it: build the wheel, install it with its pinned
# dependencies into a fresh venv (pip's cache makes a repeat cheap), run `homing demo` outside the
# repository. Usage: tools/wheel_check.sh PYTHON (the interpreter to make the venv with).
set -eu
PYTHON=${1:-python3}
REPO=$(cd "$(dirname "$0")/.." && pwd)
WORK=$(mktemp -d "${TMPDIR:-/tmp}/omnihoming-wheel-check-XXXXXX")
trap 'rm -rf "$WORK"' EXIT INT TERM HUP
# Built from a copy of the sources, so the checkout gets no build/ or egg-info litter.
mkdir "$WORK/src"
cp -r "$REPO/pyproject.toml" "$REPO/setup.py" "$REPO/README.md" "$REPO/host" "$REPO/firmware" "$WORK/src/"
"$PYTHON" -m pip wheel --quiet --no-deps --wheel-dir "$WORK/dist" "$WORK/src"
"$PYTHON" -m venv "$WORK/venv"
"$WORK/venv/bin/python" -m pip install --quiet "$WORK"/dist/omnihoming-*.whl
cd "$WORK"
"$WORK/venv/bin/homing" demo --out "$WORK/demo-out" > "$WORK/demo.txt"
grep -q "arrived after" "$WORK/demo.txt"
echo "wheel check: $(ls "$WORK"/dist) installed into a fresh venv; homing demo ran and arrived"
