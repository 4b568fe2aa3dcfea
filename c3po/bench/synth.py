"""Benchmark of the synthetic NTU-format generator (docs/synthetic.md; target: the default set well under 30 s).

Writes the default set (120 scenes per class, seed 0, with clean skeletons; 20 per class with
``quick``) into a temporary folder and reports the generation rate and the projected time for the
default set, plus the in-memory scene rate (motion, capture and noise without the file writing).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from c3po.bench import median_rate


def run(quick: bool = False) -> dict[str, float]:
    from c3po.data.skeleton import CLASSES
    from c3po.data.synth import generate_dataset, generate_scene

    scenes = 20 if quick else 120
    repeats = 1 if quick else 3
    frames = {}

    def write_set() -> int:
        with tempfile.TemporaryDirectory(prefix="c3po-bench-synth-") as tmp:
            summary = generate_dataset(Path(tmp), scenes_per_class=scenes, seed=0, clean=True)
        frames["n"] = sum(summary["frames"].values())
        return frames["n"]

    def make_scenes() -> int:
        return sum(len(generate_scene(c, i).clean) for c in CLASSES for i in range(10))

    write_rate = median_rate(write_set, repeats=1, warmup=0)  # one full set is enough
    scene_rate = median_rate(make_scenes, repeats=repeats, warmup=0)
    return {
        "synth_frames_per_s": write_rate,
        "synth_default_set_s": 60_000 / write_rate,
        "synth_scene_frames_per_s": scene_rate,
        "frames": float(frames["n"]),
    }
