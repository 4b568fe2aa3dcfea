"""Write pycgm_movement.c3d: the Plug-in Gait markers of a real C3D trial, cut small (README.md).

Run from the repository root with the original file:
``python tests/data/c3d/derive_pycgm.py Movement_trial.c3d``.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import c3d
import numpy as np

from c3po.data.c3d import MARKERS, marker_name

STEP = 4  # every fourth frame of 120 Hz: 30 Hz


def main(source: str) -> None:
    with open(source, "rb") as handle, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = c3d.Reader(handle)
        labels = [marker_name(str(x)) for x in reader.point_labels]
        rate = float(reader.point_rate)
        units = reader.get("POINT:UNITS").string_value.strip()
        frames = [p.copy() for _, p, _ in reader.read_frames()]
    keep = [labels.index(m) for m in MARKERS]
    writer = c3d.Writer(point_rate=rate / STEP, point_units=units.ljust(4))
    for points in frames[::STEP]:
        writer.add_frames([(points[keep].astype(np.float32), np.zeros((0, 0), np.float32))])
    writer.set_point_labels(list(MARKERS))
    out = Path(__file__).with_name("pycgm_movement.c3d")
    with open(out, "wb") as handle:
        writer.write(handle)
    print(f"{out}: {len(frames[::STEP])} frames at {rate / STEP:g} Hz, {out.stat().st_size} bytes")


if __name__ == "__main__":
    main(sys.argv[1])
