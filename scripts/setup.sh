#!/usr/bin/env bash
# From a fresh Debian 12 machine: installs the packages, builds hdc-eval (Release; only the
# `hdc-eval` target, which is all the main job needs: the tests and benchmarks are built by
# scripts/test.sh) and runs the main job on the bundled default data. Says how long each step took.
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/phase.sh

total=$SECONDS
phase "install packages" bash scripts/install-deps.sh
phase "configure and build hdc-eval" env HDC_TARGET=hdc-eval bash scripts/build.sh build
phase "demo (main job on the bundled data)" bash scripts/demo.sh build
echo "== setup done in $((SECONDS - total)) s"
