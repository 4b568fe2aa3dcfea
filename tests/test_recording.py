"""Reading recordings: the reader table, unusable frames, and the bridging of short gaps."""

from __future__ import annotations

import numpy as np
import pytest
from skeleton_fixtures import bodies, motion, write_scene

from c3po.data.recording import (
    ALL_ZERO,
    INPUT_SUFFIXES,
    NO_BODY,
    NO_TORSO,
    NON_FINITE,
    ZERO_ARM_BONE,
    Recording,
    frame_problems,
    read_bodies,
    read_joints_csv,
    read_recording,
    resample,
)
from c3po.data.skeleton import FPS, JOINT, MAX_GAP_S
from c3po.utils.errors import C3POError, InputFileError


def _csv(path, joints: np.ndarray, header: bool = True) -> None:
    names = [f"j{j}_{a}" for j in range(25) for a in "xyz"]
    rows = [",".join(repr(v) for v in f.reshape(-1).tolist()) for f in joints]
    path.write_text("\n".join(([",".join(names)] if header else []) + rows) + "\n")


def test_frame_problems_name_each_kind_of_unusable_frame():
    good = motion(1, seed=1)[0]
    cases = {"good": (good, "")}
    nan = good.copy()
    nan[JOINT["HandTipLeft"], 2] = np.nan
    cases["nan"] = (nan, NON_FINITE)
    inf = good.copy()
    inf[0, 0] = -np.inf
    cases["inf"] = (inf, NON_FINITE)
    cases["zeros"] = (np.zeros((25, 3)), ALL_ZERO)
    cases["one point"] = (np.full((25, 3), 0.7), NO_TORSO)
    spine = good.copy()
    spine[JOINT["SpineBase"]] = spine[JOINT["SpineMid"]]
    cases["no spine"] = (spine, NO_TORSO)
    shoulders = good.copy()
    shoulders[JOINT["ShoulderLeft"]] = shoulders[JOINT["ShoulderRight"]] + 0.004
    cases["no shoulder line"] = (shoulders, NO_TORSO)
    parallel = good.copy()  # the shoulder line along the spine
    down = parallel[JOINT["SpineBase"]] - parallel[JOINT["SpineMid"]]
    parallel[JOINT["ShoulderLeft"]] = parallel[JOINT["ShoulderRight"]] + down
    cases["shoulders along the spine"] = (parallel, NO_TORSO)
    arm = good.copy()
    arm[JOINT["WristRight"]] = arm[JOINT["ElbowRight"]]
    cases["zero forearm"] = (arm, ZERO_ARM_BONE)
    names = list(cases)
    got = frame_problems(np.stack([cases[n][0] for n in names]))
    assert dict(zip(names, got, strict=True)) == {n: cases[n][1] for n in names}
    # a whole recording of real motion has none
    assert set(frame_problems(motion(60, seed=2))) == {""}


def test_short_gaps_are_interpolated_inside_and_held_at_the_ends(tmp_path):
    joints = motion(40, seed=5)
    raw = joints.copy()
    raw[0:2] = np.nan  # held: the first usable frame, row 2
    raw[10:13] = 0.0  # interpolated between rows 9 and 13
    raw[20, JOINT["ElbowLeft"]] = raw[20, JOINT["ShoulderLeft"]]
    raw[39] = np.nan  # held: row 38
    np.save(tmp_path / "rec.npy", raw)
    _csv(tmp_path / "rec.csv", raw)
    for suffix in (".npy", ".csv"):
        rec = read_recording(tmp_path / f"rec{suffix}")
        assert len(rec) == 40 and np.isfinite(rec.joints).all()
        np.testing.assert_array_equal(rec.frames, np.arange(40))
        assert np.flatnonzero(rec.bridged).tolist() == [0, 1, 10, 11, 12, 20, 39]
        assert [(g.first, g.last, g.frames, g.problem, g.held) for g in rec.gaps] == [
            (0, 1, 2, NON_FINITE, True),
            (10, 12, 3, ALL_ZERO, False),
            (20, 20, 1, ZERO_ARM_BONE, False),
            (39, 39, 1, NON_FINITE, True),
        ]
        assert rec.bridged_frames == 7
        np.testing.assert_array_equal(rec.joints[0], joints[2])
        np.testing.assert_array_equal(rec.joints[1], joints[2])
        for k, w in zip((10, 11, 12), (0.25, 0.5, 0.75), strict=True):
            np.testing.assert_allclose(rec.joints[k], (1 - w) * joints[9] + w * joints[13])
        np.testing.assert_allclose(rec.joints[20], 0.5 * (joints[19] + joints[21]))
        np.testing.assert_array_equal(rec.joints[39], joints[38])
        keep = ~rec.bridged
        np.testing.assert_array_equal(rec.joints[keep], joints[keep])  # measured rows untouched
        assert rec.gaps[1].summary(rec.fps) == {
            "first": 10, "last": 12, "frames": 3, "seconds": pytest.approx(0.1),
            "problem": ALL_ZERO, "held": False,
        }  # fmt: skip


def test_the_longest_bridged_gap_is_max_gap_seconds_at_the_recordings_rate(tmp_path):
    limit = int(MAX_GAP_S * FPS)
    assert limit == 15
    joints = motion(60, seed=6)
    joints[20 : 20 + limit] = np.nan
    np.save(tmp_path / "ok.npy", joints)
    assert read_recording(tmp_path / "ok.npy").bridged_frames == limit
    joints[20 + limit] = np.nan  # one more
    np.save(tmp_path / "long.npy", joints)
    with pytest.raises(InputFileError) as err:
        read_recording(tmp_path / "long.npy")
    assert str(err.value) == (
        f"{tmp_path / 'long.npy'}: NaN or inf in frames 21-36: 16 frames (0.53 s), longer than "
        "the 0.5 s (15 frames at 30 Hz) that are bridged (--max-gap)"
    )
    assert read_recording(tmp_path / "long.npy", max_gap=0.6).bridged_frames == 16
    assert read_recording(tmp_path / "long.npy", fps=60).bridged_frames == 16  # 30 at 60 Hz
    with pytest.raises(InputFileError, match=r"frames 21-35 \(--strict: no gap is bridged\)$"):
        read_recording(tmp_path / "ok.npy", strict=True, max_gap=10)
    with pytest.raises(C3POError, match="--max-gap: must be a number of seconds >= 0"):
        read_recording(tmp_path / "ok.npy", max_gap=-1)


def test_a_gap_in_a_csv_names_its_line(tmp_path):
    joints = motion(40, seed=7)
    joints[5:30] = np.nan
    _csv(tmp_path / "rec.csv", joints)  # a header line: frame k is on line k + 2
    with pytest.raises(InputFileError, match=r"rec\.csv:7: NaN or inf in frames 6-30: 25 frames"):
        read_recording(tmp_path / "rec.csv")
    assert np.isnan(read_joints_csv(tmp_path / "rec.csv")[5:30]).all()  # read as written


@pytest.mark.parametrize(
    ("fill", "problem"),
    [(0.0, ALL_ZERO), (np.nan, NON_FINITE), (1.5, NO_TORSO)],
)
def test_a_recording_without_a_usable_frame_is_a_one_line_error(tmp_path, fill, problem):
    path = tmp_path / "flat.npy"
    np.save(path, np.full((40, 25, 3), fill))
    with pytest.raises(InputFileError) as err:
        read_recording(path)
    assert str(err.value) == (
        f"{path}: no usable frame in frames 1-40 ({problem}): nothing to retarget"
    )


def test_a_skeleton_file_bridges_frames_without_the_body(tmp_path):
    joints = motion(30, seed=3)
    frames = bodies(joints)
    frames[0], frames[7], frames[8], frames[-1] = [], [], [], []  # empty ends are dropped
    path = write_scene(tmp_path, "S001C001P001R001A023", frames)
    rec = read_recording(path)
    assert len(rec) == 28 and rec.frames.tolist() == list(range(1, 29))
    assert [(g.first, g.last, g.problem, g.held) for g in rec.gaps] == [(7, 8, NO_BODY, False)]
    assert np.flatnonzero(rec.bridged).tolist() == [6, 7]
    np.testing.assert_allclose(rec.joints[6], (2 * joints[6] + joints[9]) / 3, atol=1e-6)
    with pytest.raises(InputFileError, match=r"no body in frames 8-9 \(--strict"):
        read_recording(path, strict=True)
    # --body K bridges the same way
    assert read_recording(path, body=0).gaps == rec.gaps


def test_resample_keeps_the_bridged_flags():
    joints = motion(31, seed=1)
    bridged = np.zeros(31, dtype=bool)
    bridged[10] = True  # 30 Hz row 10: t = 0.333 s
    rec = resample(Recording(joints, np.arange(31, dtype=np.float64), FPS, "x", bridged))
    # 20 Hz row 6 (0.3 s) is source row 9 exactly, row 7 (0.35 s) half rows 10 and 11
    assert np.flatnonzero(rec.bridged).tolist() == [7]


def test_every_reader_has_one_suffix_table(tmp_path):
    assert INPUT_SUFFIXES[:5] == (".skeleton", ".npy", ".csv", ".json", ".c3d")
    assert {".bvh", ".amc"} <= set(INPUT_SUFFIXES)  # mocap: tests/test_mocap.py
    (tmp_path / "rec.txt").write_text("1,2,3\n")
    for read in (read_recording, read_bodies):
        with pytest.raises(InputFileError, match=r"rec\.txt: unknown recording type '\.txt'"):
            read(tmp_path / "rec.txt")
        with pytest.raises(InputFileError, match="no such file"):
            read(tmp_path / "missing.csv")
    joints = motion(5, seed=1)
    joints[2] = 0.0
    _csv(tmp_path / "rec.csv", joints, header=False)
    drawn = read_bodies(tmp_path / "rec.csv")
    assert [len(f) for f in drawn] == [1, 1, 0, 1, 1]  # a lost frame has no body to draw
    np.testing.assert_array_equal(drawn[3][0], joints[3])
