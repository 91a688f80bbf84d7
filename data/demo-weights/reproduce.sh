#!/usr/bin/env bash
# Re-creates one demo weights file from scratch (CPU, 1 thread, deterministic for the seeds below)
# and scores it against raw depth and inpainting on the bundled demo data (scripts/demo.sh's
# seed-1 TransCG-layout set) with tools/eval_transcg.py.
# Usage: data/demo-weights/reproduce.sh BUILD_DIR [VARIANT]
#   BUILD_DIR holds cli/hdc-eval; VARIANT: smfm1-btmfm1 (default), smfm1-btmfm0, smfm0-btmfm1,
#   smfm0-btmfm0. All four train with the same budget (data, 6 epochs = 360 steps, seed, recipe),
#   so that the demo ablation (Table III) compares like with like; ~4-20 min of one core each.
set -euo pipefail
cd "$(dirname "$0")/../.."
exe=${1:-build}/cli/hdc-eval
variant=${2:-smfm1-btmfm1}
case "$variant" in
  smfm1-btmfm1) flags="--smfm --btmfm";       epochs=6; arch=hdcnet ;;
  smfm1-btmfm0) flags="--smfm --no-btmfm";    epochs=6; arch=hdcnet ;;
  smfm0-btmfm1) flags="--no-smfm --btmfm";    epochs=6; arch=hdcnet ;;
  smfm0-btmfm0) flags="--no-smfm --no-btmfm"; epochs=6; arch=tdcnet ;;
  *) echo "unknown variant $variant" >&2; exit 1 ;;
esac
work=out/demo-train
data="$work/transcg-synth-seed7"
if [ ! -f "$data/metadata.json" ]; then
  rm -rf "$data"
  "$exe" synth --layout transcg --out "$data" --seed 7 --scenes 30 --perspectives 4
fi
rm -rf "$work/$variant"
# shellcheck disable=SC2086
/usr/bin/python3 tools/train.py --dataset transcg --root "$data" --split all \
  --arch hdcnet $flags --embed-dim 8 --depths 2,2,2,2 --resnet-blocks 1,1,1,1 \
  --decoder-width 16 --head-width 8 --crop 128x160 --batch-size 4 --epochs "$epochs" --lr 2e-3 \
  --warmup 20 --lr-schedule cosine --whole-image-weight 0.5 --seed 1 --threads 1 --save-every 20 \
  --log-every 5 --out "$work/$variant"
/usr/bin/python3 tools/convert_checkpoint.py --checkpoint "$work/$variant/last.pth" --compress \
  --out "data/demo-weights/$arch-demo-$variant.h5" \
  --provenance "$(cat "data/demo-weights/PROVENANCE-$variant.txt")"
rm -rf "$work/eval-data"
"$exe" synth --layout transcg --out "$work/eval-data" --seed 1
/usr/bin/python3 tools/eval_transcg.py --root "$work/eval-data" --split all \
  --weights "demo=data/demo-weights/$arch-demo-$variant.h5"
