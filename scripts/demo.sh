#!/usr/bin/env bash
# The main job on the bundled default data. Usage: scripts/demo.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
exe=${1:-build}/cli/hdc-eval
data=out/demo/transcg-synth
rm -rf "$data"
"$exe" synth --layout transcg --out "$data" --seed 1
"$exe" info --dataset transcg --root "$data" --split all --format text
