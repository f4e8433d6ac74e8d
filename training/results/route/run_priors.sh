#!/usr/bin/env bash
# The route planner's table (docs/training.md "Routes on a prior map"): the shipped policy on the
# 100 unseen lakes, deployment world, 80 s, 1,000 paired episodes, per prior; then the paired comparison.
set -euo pipefail
cd "$(dirname "$0")/../../.."
out=training/results/route
for prior in ${PRIORS:-none true surveys:1 surveys:3 surveys:5}; do
  name=${prior/:/}
  .venv/bin/python -m training evaluate --policy models/default.onnx --maps data/maps/test --episodes 1000 \
    --randomization deployment --set mixer.slew_per_s=4 --paired --prior "$prior" --json "$out/prior_$name.json"
done
.venv/bin/python -m training compare $out/prior_none.json $out/prior_true.json $out/prior_surveys1.json $out/prior_surveys3.json $out/prior_surveys5.json \
  --json $out/compare.json --md $out/compare.md
