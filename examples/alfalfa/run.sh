#!/usr/bin/env bash
# Seed 001 end to end: the seeds' and the powder's angle-of-repose chains, then the three
# seed-powder sweeps. Each part is its own project (own store, report, resume); pass --quick for
# the quick profiles. Extra arguments go to every `demcal calibrate` (e.g. -j 2).
# Usage: examples/alfalfa/run.sh [--quick] [-j N]
set -u
here="$(cd "$(dirname "$0")" && pwd)"
status=0
for part in seeds powder rebound roll slide; do  # slide after roll: it takes the roll's a3
    echo "== ${part} =="
    demcal calibrate "${here}/${part}.toml" "$@" || status=1
done
exit "${status}"
