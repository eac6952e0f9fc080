#!/usr/bin/env bash
# A short prepared check of the GPU path: a few batches of stage 1 (float32, then
# with the bfloat16 CNN) and of stage 2 with the networks on DEVICE (default cuda; the
# simulation stays on the CPU), then an evaluation, printing frames/s. Under 5 minutes on
# one GPU; DEVICE=cpu runs the same steps on a machine without one.
#   bash scripts/gpu_check.sh            # on a GPU machine
#   DEVICE=cpu bash scripts/gpu_check.sh # the same steps on the CPU
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
DEVICE=${DEVICE:-cuda}
OUT=${OUT:-$(mktemp -d)}
COMMON=(+exp=traj20 "device=$DEVICE" logger=csv logger.progress=false)
"$PY" -c "import torch; print('torch', torch.__version__, 'cuda available:', torch.cuda.is_available())"
"$PY" train.py "${COMMON[@]}" total_frames=20480 checkpoint_every=10240 "hydra.run.dir=$OUT/stage1"
"$PY" train.py "${COMMON[@]}" model.cnn_precision=bfloat16 total_frames=8192 checkpoint_every=4096 \
  "hydra.run.dir=$OUT/stage1_bf16"
"$PY" train.py "${COMMON[@]}" stage=2 "stage1_checkpoint=$OUT/stage1" total_frames=8192 checkpoint_every=4096 \
  stage2.heldout_steps=32 "hydra.run.dir=$OUT/stage2"
"$PY" evaluate.py agent=stage2 "checkpoints=[$OUT/stage2]" episodes=4 num_envs=4 progress=false "hydra.run.dir=$OUT/eval"
for run in stage1 stage1_bf16 stage2; do
  "$PY" - "$OUT/$run" <<'PY'
import sys
import numpy as np
rows = np.loadtxt(f"{sys.argv[1]}/csv/scalars/time/frames_per_s.csv", delimiter=",", ndmin=2)
print(f"{sys.argv[1]}: {int(rows[-1, 0])} frames, median {np.median(rows[1:, 1]):.0f} frames/s per batch")
PY
done
echo "outputs in $OUT"
