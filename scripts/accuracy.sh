#!/usr/bin/env bash
# Regenerates docs/ACCURACY.md's tables and charts: docs/accuracy/*.csv and docs/images/accuracy-*.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
build/tests/bench_accuracy docs/accuracy docs/images
/usr/bin/python3 tests/bench/plot_accuracy.py docs/accuracy docs/images
