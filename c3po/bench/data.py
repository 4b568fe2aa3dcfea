"""Benchmark of the data pipeline (docs/data.md, target: ``prepare`` at >= 5,000 frames/s).

Generates the default synthetic set (120 scenes per class, seed 0, with clean skeletons; 20 per
class with ``quick``) into a temporary folder, then times :func:`c3po.data.prepare.prepare` on it
(parse, refine, align, split, write) and the reader alone. Rates count every frame of every
file read, kept or not.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from c3po.bench import median_rate


def run(quick: bool = False) -> dict[str, float]:
    from c3po.data.default import DEFAULT_SCENES_PER_CLASS
    from c3po.data.ntu import read_skeleton
    from c3po.data.prepare import prepare
    from c3po.data.synth import generate_dataset

    scenes = 20 if quick else DEFAULT_SCENES_PER_CLASS
    repeats = 1 if quick else 3
    with tempfile.TemporaryDirectory(prefix="c3po-bench-data-") as tmp:
        raw = Path(tmp) / "raw"
        generate_dataset(raw, scenes_per_class=scenes, seed=0, clean=True)
        files = sorted(raw.glob("*.skeleton"))
        last = {}

        def do_prepare() -> int:
            report = prepare(raw, Path(tmp) / "data.npz", seed=0)
            last["report"] = report
            return report.frames_read

        def do_parse() -> int:
            return sum(len(read_skeleton(f).frames) for f in files)

        prepare_rate = median_rate(do_prepare, repeats=repeats, warmup=0 if quick else 1)
        parse_rate = median_rate(do_parse, repeats=repeats, warmup=0)
        report = last["report"]
    kept = sum(s.train_frames + s.test_frames for s in report.classes.values())
    return {
        "prepare_frames_per_s": prepare_rate,
        "parse_frames_per_s": parse_rate,
        "frames": float(report.frames_read),
        "kept_frames": float(kept),
        "files": float(report.files),
    }
