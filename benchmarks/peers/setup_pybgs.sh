#!/usr/bin/env bash
# Build BGSLibrary's Python module (pybgs) in its own virtualenv for the peer
# columns of the motion benchmarks.  Needs root for apt-get; about 3 minutes.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${PYBGS_VENV:-$here/../.peers/pybgs}"
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import pybgs" 2>/dev/null; then
  echo "pybgs already in $venv"; exit 0
fi
if ! pkg-config --exists opencv4 2>/dev/null; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libopencv-dev cmake
fi
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet numpy pillow
"$venv/bin/pip" install --quiet pybgs
"$venv/bin/python" -c "import pybgs; print('pybgs ready in $venv')"
