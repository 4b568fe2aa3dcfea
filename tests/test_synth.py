"""The synthetic NTU-format generator: determinism, file contents, bad files, class motions."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from c3po.data.align import align
from c3po.data.ntu import parse_name, read_skeleton
from c3po.data.skeleton import BONES, CLASSES, JOINT, NTU_ACTION
from c3po.data.synth import (
    BAD_KINDS,
    BAD_RATE,
    MANIFEST,
    canonical_motion,
    generate_dataset,
    generate_scene,
    scene_kind,
    scene_name,
)
from c3po.data.synth.body import HEIGHT_RANGE, make_performer
from c3po.data.synth.kinect import COLOR_BASELINE, COLOR_C, COLOR_F, DEPTH_C, DEPTH_F
from c3po.utils.errors import C3POError

SCENES = 12  # per class in the shared small set (72 files)
SEED = 3


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> tuple[Path, dict, dict]:
    out = tmp_path_factory.mktemp("synth")
    summary = generate_dataset(out, scenes_per_class=SCENES, seed=SEED, clean=True)
    manifest = json.loads((out / MANIFEST).read_text())["scenes"]
    return out, summary, manifest


def _body_frames(sk) -> np.ndarray:
    return np.flatnonzero(sk.body_counts() > 0)


def _positions(sk) -> np.ndarray:
    """Camera-space joints of the (single) body of every frame that has one."""
    return np.stack([sk.frames[t][0].joints[:, :3] for t in _body_frames(sk)])


# --------------------------------------------------------------------------------------------
# Names, determinism, file layout


def test_scene_names_are_ntu_and_unique_per_class():
    for cls in CLASSES:
        names = [scene_name(cls, i) for i in range(1020)]
        assert len(set(names)) == len(names)
        ids = [parse_name(n) for n in names]
        assert {i.action for i in ids} == {NTU_ACTION[cls]}
        assert {i.camera for i in ids} == {1, 2, 3}
        assert {i.replication for i in ids} == {1, 2}
        assert {i.setup for i in ids} == set(range(1, 18))
        assert max(i.performer for i in ids) <= 40
    with pytest.raises(C3POError, match="out of range"):
        scene_name("salute", 10**6)
    with pytest.raises(C3POError, match="unknown class"):
        scene_name("juggling", 0)


def test_same_seed_gives_byte_identical_files(tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    generate_dataset(a, scenes_per_class=2, seed=11, clean=True)
    generate_dataset(b, scenes_per_class=2, seed=11, clean=True)
    generate_dataset(c, scenes_per_class=2, seed=12, clean=True)
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert len([f for f in files if f.suffix == ".skeleton"]) == 12
    assert len([f for f in files if f.suffix == ".npy"]) == 12
    assert files == sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    for f in files:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    differing = [
        f for f in files if f.suffix == ".skeleton" and (a / f).read_bytes() != (c / f).read_bytes()
    ]
    assert len(differing) == 12
    assert not list(a.rglob("*.tmp"))


def test_scene_does_not_depend_on_set_size(dataset):
    out, _, _ = dataset
    scene = generate_scene("wipe_face", 5, seed=SEED)
    on_disk = read_skeleton(out / f"{scene.name}.skeleton")
    assert len(on_disk) == len(scene.skeleton)
    for got, want in zip(on_disk.frames, scene.skeleton.frames, strict=True):
        assert got == want  # body id, info and all joint values exactly


def test_summary_counts(dataset):
    out, summary, manifest = dataset
    assert summary["files"] == {c: SCENES for c in CLASSES}
    assert len(list(out.glob("*.skeleton"))) == 6 * SCENES == len(manifest)
    for cls in CLASSES:
        lengths = [m["frames"] for m in manifest.values() if m["class"] == cls]
        assert summary["frames"][cls] == sum(lengths)
        assert 40 <= min(lengths) and max(lengths) <= 120
        kinds = [m["kind"] for m in manifest.values() if m["class"] == cls]
        assert {k: kinds.count(k) for k in BAD_KINDS} == summary["bad_per_class"][cls]
    assert sum(summary["bad"].values()) == sum(m["kind"] != "good" for m in manifest.values())


def test_bad_input_is_a_one_line_error(tmp_path):
    with pytest.raises(C3POError, match="scenes_per_class"):
        generate_dataset(tmp_path / "x", scenes_per_class=0)
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    with pytest.raises(C3POError, match="not a folder"):
        generate_dataset(blocker, scenes_per_class=1)
    assert blocker.read_text() == "keep me"
    with pytest.raises(C3POError, match="fps"):
        canonical_motion("salute", fps=0)


# --------------------------------------------------------------------------------------------
# Bodies, capture geometry, Kinect fields


def test_performers_anthropometry_and_handedness():
    people = [make_performer(pid, np.random.default_rng([0, 1, pid])) for pid in range(400)]
    heights = np.array([p.height for p in people])
    assert HEIGHT_RANGE[0] <= heights.min() and heights.max() <= HEIGHT_RANGE[1]
    assert 1.65 < heights.mean() < 1.75 and heights.std() > 0.06
    left = np.mean([p.left_handed for p in people])
    assert 0.02 < left < 0.15
    # Proportions follow height, with per-subject jitter.
    arm = np.array([p.arm_reach for p in people]) / heights
    assert 0.28 < arm.mean() < 0.34 and arm.std() > 0.005


def test_clean_ground_truth_is_rigid_and_close_to_the_noisy_file(dataset):
    out, _, manifest = dataset
    errors = []
    for stem, meta in manifest.items():
        clean = np.load(out / "clean" / f"{stem}.npy")
        sk = read_skeleton(out / f"{stem}.skeleton")
        assert clean.shape == (len(sk), 25, 3) and clean.dtype == np.float64
        bones = np.linalg.norm(
            clean[:, [c for _, c in BONES]] - clean[:, [p for p, _ in BONES]], axis=-1
        )
        assert np.ptp(bones, axis=0).max() < 1e-9  # a rigid body: constant bone lengths
        stature = bones[0, [0, 19]].sum() / meta["height"]  # SpineMid + SpineShoulder bones
        assert 0.22 < stature < 0.31
        if meta["kind"] == "good":
            frames = _body_frames(sk)
            torso = [JOINT[n] for n in ("SpineBase", "SpineMid", "SpineShoulder", "Neck")]
            err = np.linalg.norm(_positions(sk)[:, torso] - clean[frames][:, torso], axis=-1)
            errors.append(np.median(err))
    assert max(errors) < 0.04  # torso joints within a few centimetres of the ground truth


def test_kinect_camera_space_and_projections(dataset):
    out, _, manifest = dataset
    inferred = {"front": [], "side": []}
    for stem, meta in manifest.items():
        sk = read_skeleton(out / f"{stem}.skeleton")
        main = [b for f in sk.frames for b in f]  # also the spurious second bodies
        j = np.stack([b.joints for b in main])
        x, y, z = j[..., 0], j[..., 1], j[..., 2]
        assert 1.5 < np.median(z) < 4.0  # metres in front of the sensor
        if meta["kind"] != "second_body":  # camera height 0.6-1.6 m, pelvis about 0.9 m
            assert -1.0 < np.median(y[:, JOINT["SpineBase"]]) < 0.6
        np.testing.assert_allclose(j[..., 3], DEPTH_C[0] + DEPTH_F * x / z, atol=2e-3)
        np.testing.assert_allclose(j[..., 4], DEPTH_C[1] - DEPTH_F * y / z, atol=2e-3)
        np.testing.assert_allclose(
            j[..., 5], COLOR_C[0] + COLOR_F * (x + COLOR_BASELINE) / z, atol=5e-3
        )
        np.testing.assert_allclose(j[..., 6], COLOR_C[1] - COLOR_F * y / z, atol=5e-3)
        inside = (j[..., 3] >= 0) & (j[..., 3] < 512) & (j[..., 4] >= 0) & (j[..., 4] < 424)
        assert inside.mean() > 0.95
        np.testing.assert_allclose(np.linalg.norm(j[..., 7:11], axis=-1), 1.0, atol=1e-5)
        assert set(np.unique(j[..., 11])) <= {1.0, 2.0}
        info = np.stack([b.info for b in main])
        assert (info[:, 8] == 2).all() and (np.abs(info[:, 6:8]) <= 1).all()
        assert all(b.body_id > 2**56 for b in main)
        if meta["kind"] == "good":
            view = abs(meta["view_deg"])
            if view < 20 or view > 70:
                inferred["front" if view < 20 else "side"].append(np.mean(j[..., 11] == 1))
    assert inferred["front"] and inferred["side"]
    # Self-occlusion: the far arm and leg are inferred in side views.
    assert np.mean(inferred["side"]) > 2 * np.mean(inferred["front"]) + 0.02


def test_left_right_follow_the_performer(dataset):
    """Kinect left joints are the performer's left: in the torso frame they have y > 0."""
    out, _, manifest = dataset
    for stem in list(manifest)[:12]:
        p = align(np.load(out / "clean" / f"{stem}.npy"))
        assert (p[:, JOINT["HipLeft"], 1] > 0).all() and (p[:, JOINT["HipRight"], 1] < 0).all()
        assert (p[:, JOINT["Head"], 2] > 0.25).all()  # z up
        assert (p[:, JOINT["FootLeft"], 0] > p[:, JOINT["AnkleLeft"], 0]).all()  # x forward


# --------------------------------------------------------------------------------------------
# Bad files


def _bone_instability(p: np.ndarray) -> float:
    """Median over the body bones of std / mean of the bone length (0 for a rigid body)."""
    body = [(a, c) for a, c in BONES if c not in {21, 22, 23, 24}]
    lengths = np.linalg.norm(p[:, [c for _, c in body]] - p[:, [a for a, _ in body]], axis=-1)
    return float(np.median(lengths.std(0) / lengths.mean(0)))


def test_bad_file_schedule_matches_the_rates():
    kinds = {c: [scene_kind(c, i, seed=5) for i in range(300)] for c in CLASSES}
    for cls, ks in kinds.items():
        bad = np.mean([k != "good" for k in ks])
        assert abs(bad - BAD_RATE[cls]) < 0.02
        for kind in BAD_KINDS:
            assert ks.count(kind) >= 0.25 * BAD_RATE[cls] * len(ks)
    overall = np.mean([k != "good" for ks in kinds.values() for k in ks])
    assert 0.25 <= overall <= 0.5


def test_every_bad_file_shows_its_defect_and_good_files_do_not(dataset):
    out, summary, manifest = dataset
    assert all(n > 0 for n in summary["bad"].values())
    for stem, meta in manifest.items():
        sk = read_skeleton(out / f"{stem}.skeleton")
        counts = sk.body_counts()
        inside = counts[np.flatnonzero(counts)[0] : np.flatnonzero(counts)[-1] + 1]
        gap, multi = bool((inside == 0).any()), bool((inside > 1).any())
        kind = meta["kind"]
        assert gap == (kind == "empty_frames"), stem
        assert multi == (kind == "second_body"), stem
        if kind in ("good", "severe_jitter"):
            score = _bone_instability(_positions(sk))
            assert (score > 0.25) if kind == "severe_jitter" else (score < 0.2), (stem, score)
        if kind == "second_body":
            ghost = [b for f in sk.frames if len(f) > 1 for b in f]
            ids = {b.body_id for b in ghost}
            assert len(ids) == 2
            # The spurious body is flat (no standing person): small vertical spread.
            spreads = []
            for body_id in ids:
                p = np.stack([b.joints[:, :3] for b in ghost if b.body_id == body_id])
                spreads.append(np.ptp(p[..., 1], axis=1).mean() / np.ptp(p[..., 0], axis=1).mean())
            assert min(spreads) < 0.8


# --------------------------------------------------------------------------------------------
# Class motions: signatures in the torso frame


def _side(side: str) -> tuple[int, int, int, int, int]:
    s = "Right" if side == "right" else "Left"
    return tuple(JOINT[f"{n}{s}"] for n in ("Shoulder", "Elbow", "Wrist", "Hand", "HandTip"))  # type: ignore[return-value]


def signature(cls: str, p: np.ndarray, hand: str = "right", loose: bool = False) -> float:
    """Fraction of frames showing the class's defining pose (0 when its motion is absent).

    ``p``: torso-frame joints ``[T, 25, 3]``; ``hand``: the performing hand; ``loose`` widens the
    tolerances for noisy recordings.
    """
    head = p[:, JOINT["Head"]]
    tol = 0.05 if loose else 0.0
    if cls == "cheer_up":
        lw, rw = p[:, JOINT["WristLeft"], 2], p[:, JOINT["WristRight"], 2]
        return float(((lw > head[:, 2] - tol) & (rw > head[:, 2] - tol)).mean())
    if cls == "palms_together":
        lw, rw = p[:, JOINT["WristLeft"]], p[:, JOINT["WristRight"]]
        ok = (np.linalg.norm(lw - rw, axis=-1) < 0.1 + tol) & (lw[:, 0] > 0.15) & (rw[:, 0] > 0.15)
        ok &= (lw[:, 2] > -tol) & (lw[:, 2] < p[:, JOINT["Neck"], 2])
        return float(ok.mean())
    if cls == "wipe_face":
        best = 0.0
        for side in ("right", "left") if hand == "both" else (hand,):
            h = p[:, _side(side)[3]]
            near = np.linalg.norm(h - head, axis=-1) < 0.15 + tol
            path = np.linalg.norm(np.diff(h, axis=0), axis=-1)[near[1:] & near[:-1]].sum()
            best = max(best, float(near.mean()) if path > 0.15 else 0.0)
        return best
    s, e, w, _, tip = _side(hand)
    if cls == "hand_waving":
        other_s, _, other_w, _, _ = _side("left" if hand == "right" else "right")
        active = p[:, w, 2] > p[:, s, 2]
        if active.sum() < 5 or np.mean(p[:, other_w, 2] < p[:, other_s, 2]) < 0.95:
            return 0.0
        above = np.mean(p[active, w, 2] > p[active, e, 2])
        lateral = p[active, w, 1] - np.median(p[active, w, 1])
        state, swings = 0, 0
        for v in lateral:  # side-to-side swings, with hysteresis
            now = 1 if v > 0.025 else -1 if v < -0.025 else 0
            if now and now != state:
                swings += state != 0
                state = now
        return float(active.mean()) if above > (0.85 if loose else 0.95) and swings >= 2 else 0.0
    if cls == "pointing":
        reach = np.median(
            np.linalg.norm(p[:, e] - p[:, s], axis=-1) + np.linalg.norm(p[:, w] - p[:, e], axis=-1)
        )
        a, b = p[:, s] - p[:, e], p[:, w] - p[:, e]
        cos = (a * b).sum(-1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
        straight = np.degrees(np.arccos(np.clip(cos, -1, 1))) > (135 if loose else 145)
        return float(((p[:, w, 0] - p[:, s, 0] > 0.6 * reach) & straight).mean())
    if cls == "salute":
        near = np.linalg.norm(p[:, tip] - head, axis=-1) < 0.15 + tol
        elbow_out = (np.abs(p[:, e, 1]) > np.abs(p[:, s, 1]) + 0.05) & (
            p[:, e, 2] > p[:, s, 2] - 0.15
        )
        return float((near & elbow_out).mean())
    raise ValueError(cls)


@pytest.mark.parametrize("cls", CLASSES)
def test_canonical_motion_shows_its_own_signature_only(cls):
    p = canonical_motion(cls)
    assert p.shape[1:] == (25, 3) and np.isfinite(p).all()
    assert 20 <= len(p) <= 100  # one or two repetitions at 20 fps
    np.testing.assert_allclose(p[:, JOINT["SpineMid"]], 0.0, atol=1e-12)
    np.testing.assert_allclose(
        p[:, JOINT["ShoulderLeft"], [0, 2]], p[:, JOINT["ShoulderRight"], [0, 2]], atol=1e-9
    )
    scores = {other: signature(other, p) for other in CLASSES}
    assert scores[cls] >= 0.2, scores
    assert all(v == 0.0 for k, v in scores.items() if k != cls), scores
    # Starts and ends at rest: hands down by the hips.
    for w, s in (
        (JOINT["WristLeft"], JOINT["ShoulderLeft"]),
        (JOINT["WristRight"], JOINT["ShoulderRight"]),
    ):
        assert p[0, w, 2] < p[0, s, 2] - 0.4 and p[-1, w, 2] < p[-1, s, 2] - 0.4


def test_canonical_motion_resamples_in_time():
    slow, fast = (
        canonical_motion("hand_waving", fps=20.0),
        canonical_motion("hand_waving", fps=40.0),
    )
    assert abs(len(fast) - 2 * len(slow)) <= 2
    np.testing.assert_allclose(fast[::2][: len(slow) - 1], slow[: len(slow) - 1], atol=1e-9)


def test_class_signatures_on_clean_and_noisy_scenes(dataset):
    out, _, manifest = dataset
    hits = {"clean": [], "noisy": []}
    for stem, meta in manifest.items():
        if meta["kind"] != "good":
            continue
        cls, hand = meta["class"], meta["hand"]
        clean = align(np.load(out / "clean" / f"{stem}.npy"))
        noisy = align(_positions(read_skeleton(out / f"{stem}.skeleton")))
        hits["clean"].append(signature(cls, clean, hand) > 0.1)
        hits["noisy"].append(signature(cls, noisy, hand, loose=True) > 0.05)
    assert len(hits["clean"]) >= 30
    assert np.mean(hits["clean"]) >= 0.95, hits
    assert np.mean(hits["noisy"]) >= 0.8, hits


def test_left_handed_performers_use_their_left_arm():
    left = [
        pid
        for pid in range(1, 41)
        if make_performer(pid, np.random.default_rng([0, 1, pid])).left_handed
    ]
    assert left
    index = next(
        i for i in range(1020) if parse_name(scene_name("pointing", i)).performer == left[0]
    )
    scene = generate_scene("pointing", index, seed=0)
    assert scene.meta["hand"] == "left"
    p = align(scene.clean)
    assert signature("pointing", p, "left") > 0.1 and signature("pointing", p, "right") == 0.0
