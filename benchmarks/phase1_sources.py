"""Phase 1's skeleton model on each source of motion: how well ``psi_s(rho_s(x))`` reconstructs
the test frames of the synthetic set and of the real sets, and how far its output lies from the
clean motion (docs/results.md, "Phase 1 on real motion").

    python benchmarks/phase1_sources.py --run NAME=RUN_DIR [--run ...] [--sets DIR]

``--sets`` is the folder of ``benchmarks/real_motion.sh build`` (runs/real-motion). Per run and
test set: the mean per-joint distance (cm) of the reconstruction to its input, and where the set
holds the clean motion, the distance of the input and of the reconstruction to the clean motion
over the six arm joints (what phase 2's reward sees). Prints one Markdown table.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from c3po.data.default import default_dataset
from c3po.data.prepared import load_prepared
from c3po.policies.phase1_models import load_phase1
from c3po.train.phase1 import denoising, skeleton_error_cm

SETS = ("hdm05_subjects", "hdm05_categories", "cmu_dance", "workspace")
CONDITIONS = ("kinect", "clean")


def figures(vae, path: Path) -> tuple[int, float, float | None, float | None]:
    """(frames, reconstruction cm, input-to-clean arm cm, reconstruction-to-clean arm cm)."""
    test = load_prepared(path).test
    x = torch.as_tensor(test.x, dtype=torch.float32).reshape(len(test), -1)
    recon = skeleton_error_cm(vae, x)
    if test.clean is None:
        return len(test), recon, None, None
    clean = torch.as_tensor(test.clean, dtype=torch.float32).reshape(len(test), -1)
    d = denoising(vae, x, clean)
    return len(test), recon, d["noisy_arm_cm"], d["filtered_arm_cm"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="append", required=True, metavar="NAME=RUN_DIR")
    parser.add_argument("--sets", default="runs/real-motion")
    args = parser.parse_args()
    sets = [("synthetic", "", default_dataset())]
    sets += [(s, c, Path(args.sets) / f"{s}_{c}.npz") for s in SETS for c in CONDITIONS]
    print("| phase-1 run | test set | condition | frames | reconstruction, cm | "
          "input to clean, arms, cm | reconstruction to clean, arms, cm |")  # fmt: skip
    print("|---|---|---|---:|---:|---:|---:|")
    for name, run in (r.split("=", 1) for r in args.run):
        vae = load_phase1(run).skeleton
        for set_, cond, path in sets:
            n, recon, noisy, filtered = figures(vae, path)
            cells = [f"{v:.2f}" if v is not None else "-" for v in (noisy, filtered)]
            print(
                f"| {name} | {set_} | {cond or '-'} | {n:,} | {recon:.2f} | {' | '.join(cells)} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
