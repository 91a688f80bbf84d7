#!/usr/bin/env bash
# The main job on the bundled default data. Usage: scripts/demo.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
exe=${1:-build}/cli/hdc-eval
demo=out/demo

# Synthetic look-alikes of both datasets, in their exact on-disk layouts (deterministic, small).
rm -rf "$demo/transcg-synth" "$demo/cleargrasp-synth"
"$exe" synth --layout transcg --out "$demo/transcg-synth" --seed 1
"$exe" synth --layout cleargrasp --out "$demo/cleargrasp-synth" --seed 1
"$exe" info --dataset transcg --root "$demo/transcg-synth" --split all --format text
"$exe" info --dataset cleargrasp --root "$demo/cleargrasp-synth" --format text

# The real ClearGrasp sample frames, where the shared fixtures are present.
sample=../shared/fixtures/cleargrasp-sample
if [ -d "$sample" ]; then
  "$exe" info --dataset cleargrasp --root "$sample" --format text
fi
