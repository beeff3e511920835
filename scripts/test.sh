#!/usr/bin/env bash
# Builds cutflow if needed (installing missing packages) and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
ctest --test-dir build --output-on-failure
