#!/usr/bin/env bash
# Create the norfair virtualenv for the peer column of the MOT speed benchmark
# (benchmarks/bench_mot.py, `livetrack bench mot`).  norfair needs numpy < 2, so it
# lives apart from livetrack's environment.  About a minute; needs PyPI.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${NORFAIR_VENV:-$here/../.peers/norfair}"
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import norfair" 2>/dev/null; then
  echo "norfair already in $venv"; exit 0
fi
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet norfair "numpy<2"
"$venv/bin/python" -c "import norfair, numpy; print('norfair', norfair.__version__, 'numpy', numpy.__version__, 'ready in $venv')"
