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

# The main job: the demo HDCNet (both fusion modules on; DEMO weights trained on synthetic data
# only, see data/demo-weights/README.md) on the CPU runner beside the built-in baselines, on the
# synthetic TransCG data under the `transcg` protocol, with predictions.h5, tables, error maps
# and report.html in the output folder.
w=data/demo-weights
rm -rf "$demo/eval-transcg" "$demo/ablate-transcg"
"$exe" --dataset transcg --root "$demo/transcg-synth" --split all \
  --weights hdcnet=$w/hdcnet-demo-smfm1-btmfm1.h5 \
  --method raw --method inpaint --out "$demo/eval-transcg"

# The SMFM/BTMFM ablation over the four demo variants (Table III layout).
"$exe" ablate --dataset transcg --root "$demo/transcg-synth" --split all \
  --variant none=$w/tdcnet-demo-smfm0-btmfm0.h5 --variant smfm=$w/hdcnet-demo-smfm1-btmfm0.h5 \
  --variant btmfm=$w/hdcnet-demo-smfm0-btmfm1.h5 --variant both=$w/hdcnet-demo-smfm1-btmfm1.h5 \
  --out "$demo/ablate-transcg"
echo "demo: reports at $demo/eval-transcg/report.html and $demo/ablate-transcg/report.html"
