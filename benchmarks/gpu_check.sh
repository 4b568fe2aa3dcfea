#!/usr/bin/env bash
# The CUDA path on a machine with a GPU, in under 5 minutes: the tests that take a device, a
# smoke training on cuda (phases 1-3: the networks, losses and rollouts on the GPU, the
# simulation on the CPU) and the phase-2 and inference figures with the networks on cuda.
# Run from the repository root with the project installed (pip install -e ".[dev]").
# Writes its logs and figures under ${OUT:-gpu_check}/.
set -euo pipefail
out="${OUT:-gpu_check}"
mkdir -p "$out"
python - <<'PY' | tee "$out/device.txt"
import torch
assert torch.cuda.is_available(), "no CUDA device: this script is for a GPU machine"
print(torch.__version__, torch.version.cuda, torch.cuda.get_device_name(0))
PY
python -m pytest -q -x tests/test_device.py 2>&1 | tee "$out/tests.txt"
c3po train nao-paper phases=[1,2,3] budget=smoke device=cuda run_dir="$out/run-cuda" \
    2>&1 | tee "$out/train.txt"
c3po bench --only phase2 --device cuda --quick --json 2>&1 | tee "$out/bench_phase2_cuda.txt"
c3po bench --only phase2 --quick --json 2>&1 | tee "$out/bench_phase2_cpu.txt"
c3po bench --only inference --quick --json 2>&1 | tee "$out/bench_inference.txt"
python - "$out" <<'PY'
import json, sys
from pathlib import Path
out = Path(sys.argv[1])
fig = {}
for name in ("cuda", "cpu"):
    line = (out / f"bench_phase2_{name}.txt").read_text().strip().splitlines()[-1]
    fig[name] = json.loads(line)["phase2"]["phase2_frames_per_s"]
print(f"phase 2 end to end: cuda {fig['cuda']:.0f} frames/s, cpu {fig['cpu']:.0f} "
      f"(ratio {fig['cuda'] / fig['cpu']:.2f})")
PY
