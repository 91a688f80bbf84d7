#!/usr/bin/env bash
# From a fresh Debian 12 machine: installs the packages, builds hdc-eval (Release) and runs the
# main job on the bundled default data.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh build
bash scripts/demo.sh build
