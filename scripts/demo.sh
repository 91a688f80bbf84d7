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

# The main job: score the built-in baselines on the synthetic TransCG data under the `transcg`
# protocol, with tables, error maps and report.html in the output folder.
"$exe" --dataset transcg --root "$demo/transcg-synth" --split all \
  --method raw --method inpaint --out "$demo/eval-transcg"

# One frame through the CPU runner with the demo HDCNet weights (trained on synthetic data only).
weights=data/demo-weights/hdcnet-demo-smfm1-btmfm1.h5
frame="$demo/transcg-synth/scene1/0"
"$exe" run-model --weights "$weights" --rgb "$frame/rgb1.png" --depth "$frame/depth1.png" \
  --depth-scale 0.001 --out "$demo/scene1-0-d435-pred.npy"
echo "demo: report at $demo/eval-transcg/report.html"
