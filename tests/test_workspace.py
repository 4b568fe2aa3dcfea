"""The arm-workspace source (c3po.data.workspace): human bodies, arms over the whole
reachable sphere, deterministic, and a mocap set the virtual Kinect and prepare take."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from c3po.data.align import align
from c3po.data.mocap_set import load_mocap_set
from c3po.data.skeleton import JOINT
from c3po.data.workspace import WORKSPACE_CLASS, workspace_set


def _bone(j: np.ndarray, a: str, b: str) -> np.ndarray:
    return np.linalg.norm(j[:, JOINT[a]] - j[:, JOINT[b]], axis=-1)


def _directions(clips, side: str) -> np.ndarray:
    """Unit shoulder -> wrist directions in the torso frame (x forward, y left, z up)."""
    out = []
    for clip in clips:
        j = align(clip.joints)
        d = j[:, JOINT[f"Wrist{side}"]] - j[:, JOINT[f"Shoulder{side}"]]
        out.append(d / np.linalg.norm(d, axis=-1, keepdims=True))
    return np.concatenate(out)


def test_clips_are_rigid_human_bodies_and_deterministic():
    clips = workspace_set(12, seed=3)
    assert len(clips) == 12 and {c.cls for c in clips} == {WORKSPACE_CLASS}
    assert len({c.subject for c in clips}) == 12
    for clip in clips:
        assert 90 <= len(clip.joints) <= 180
        for a, b in [("ShoulderLeft", "ElbowLeft"), ("ElbowRight", "WristRight")]:
            bone = _bone(clip.joints, a, b)
            assert np.ptp(bone) < 1e-9 and 0.2 < bone[0] < 0.4  # one body, human proportions
        # the performer faces the camera: the left shoulder on the camera's -x side
        assert np.median(clip.joints[:, JOINT["ShoulderLeft"], 0]) < 0
        assert 2.0 < np.median(clip.joints[:, JOINT["SpineMid"], 2]) < 4.0
    again = workspace_set(12, seed=3)
    np.testing.assert_array_equal(again[5].joints, clips[5].joints)
    assert not np.allclose(workspace_set(12, seed=4)[5].joints[:90], clips[5].joints[:90])


def test_the_arms_cover_the_reachable_sphere():
    """Every wrist direction of the front half and the sides, up and down, is reached: all
    cells of a 30-degree grid over azimuth -30..120 (toward the arm's side) and elevation
    -75..75 hold frames, for either arm."""
    clips = workspace_set(60)
    for side, lat in (("Left", 1), ("Right", -1)):
        d = _directions(clips, side)
        az = np.degrees(np.arctan2(lat * d[:, 1], d[:, 0]))
        el = np.degrees(np.arcsin(np.clip(d[:, 2], -1, 1)))
        hist, _, _ = np.histogram2d(az, el, bins=[np.arange(-30, 121, 30), np.arange(-75, 76, 30)])
        assert hist.min() > 0, hist
        assert (el > 60).mean() > 0.02 and (el < -60).mean() > 0.02  # overhead and down


def test_the_command_writes_a_set_the_virtual_kinect_and_prepare_take(tmp_path):
    out = tmp_path / "ws.npz"
    run = [sys.executable, "-m", "c3po", "data"]
    got = subprocess.run(run + ["workspace", "--out", str(out), "--clips", "6", "--json"],
                         capture_output=True, text=True, check=True)  # fmt: skip
    summary = json.loads(got.stdout.strip().splitlines()[-1])
    assert summary["clips"] == 6 and summary["frames"] == load_mocap_set(out).frames
    subprocess.run(run + ["kinect", str(out), "--out", str(tmp_path / "raw"), "--cameras", "1"],
                   capture_output=True, text=True, check=True)  # fmt: skip
    assert len(list((tmp_path / "raw").glob("*.skeleton"))) == 6
    bad = subprocess.run(run + ["workspace", "--out", str(tmp_path / "x.txt")],
                         capture_output=True, text=True)  # fmt: skip
    assert bad.returncode == 2 and "--out" in bad.stderr and not (tmp_path / "x.txt").exists()
    with pytest.raises(ValueError, match="clips"):
        workspace_set(0)


def _mix_with_source(name: str, part: str, repeat: tuple[int, ...]):
    """``(path, mix, kinect, clean)`` of the named mix ``name``, the training mix with one more
    source (``<part>_kinect.npz`` and ``<part>_clean.npz`` beside it), after checking that it is
    a named set of its own and that its training split is the mix's plus each view ``repeat``
    times."""
    from c3po.data.default import MIX, dataset_key, dataset_path, is_named_dataset
    from c3po.data.prepared import load_prepared

    assert is_named_dataset(name) and dataset_key(name) != dataset_key(MIX)
    path = dataset_path(name)
    mix, base = load_prepared(path), load_prepared(dataset_path(MIX))
    kin = load_prepared(path.parent / f"{part}_kinect.npz")
    clean = load_prepared(path.parent / f"{part}_clean.npz")
    assert len(mix.train) == len(base.train) + repeat[0] * len(kin.train) + (
        repeat[1] * len(clean.train)
    )
    return path, mix, kin, clean


def test_the_workspace_mix_adds_both_views_of_the_source_with_performers_held_out():
    """``data=synthetic+hdm05+workspace``: the training mix and the workspace source through
    the virtual Kinect (one camera) and clean, each once; the four held-out performers only in
    the test split."""
    from c3po.data.default import WORKSPACE_MIX, WORKSPACE_REPEAT, WORKSPACE_TEST_SUBJECTS
    from c3po.data.prepare import sidecar_path

    path, mix, kin, clean = _mix_with_source(WORKSPACE_MIX, "workspace", WORKSPACE_REPEAT)
    assert len(kin.train) == len(clean.train) > 10_000
    assert WORKSPACE_CLASS in mix.classes
    train = sidecar_path(path, "train.txt").read_text().split()
    test = sidecar_path(path, "test.txt").read_text().split()
    held = [s for s in test if s.startswith("workspace_")]
    assert held and not any(s.startswith("workspace_") and s in held for s in train)
    # the clean clips of a held-out performer: clip k is performer k % 40
    assert all(f"p{int(s.split('_')[1]) % 40:02d}" in WORKSPACE_TEST_SUBJECTS for s in held)


def test_the_cmu_mix_adds_six_more_people_with_one_held_out():
    """``data=synthetic+hdm05+cmu``: the training mix and the shipped CMU subjects through the
    virtual Kinect (three cameras) and clean (twice); subject 03 only in the test split."""
    from c3po.data.default import CMU_MIX, CMU_REPEAT, CMU_TEST_SUBJECTS
    from c3po.data.prepare import sidecar_path

    path, mix, kin, clean = _mix_with_source(CMU_MIX, "cmu", CMU_REPEAT)
    assert len(clean.train) > 12_000 and len(kin.train) > 2.5 * len(clean.train)
    assert {"dance", "basketball"} <= set(mix.classes)
    held = sidecar_path(path.parent / "cmu_clean.npz", "test.txt").read_text().split()
    train = sidecar_path(path.parent / "cmu_clean.npz", "train.txt").read_text().split()
    assert held and all(s.startswith("003_") for s in held)
    assert not any(s.startswith("003_") for s in train) and CMU_TEST_SUBJECTS == ("03",)
