"""Refinement rules, the noise score, exclusion lists and the seeded split."""

from __future__ import annotations

import numpy as np
import pytest
from skeleton_fixtures import bodies, motion

from c3po.data.ntu import Body, SkeletonFile
from c3po.data.refine import (
    MIN_FRAMES,
    NOISE_THRESHOLD_CM,
    load_exclusions,
    noise_score,
    refine,
    split_scenes,
)
from c3po.utils.errors import InputFileError


def _file(frames: list[list[Body]]) -> SkeletonFile:
    return SkeletonFile(frames, "S001C001P001R001A022")


def test_leading_and_trailing_empty_frames_are_dropped():
    frames = [[]] * 3 + bodies(motion(30)) + [[]] * 2
    res = refine(_file(frames))
    assert res.kept
    np.testing.assert_array_equal(res.frames, np.arange(3, 33))
    np.testing.assert_array_equal(res.joints, motion(30))


def test_interior_empty_frame_is_a_gap():
    frames = bodies(motion(30))
    frames[10] = []
    res = refine(_file(frames))
    assert res.reason == "gap" and "frame 11" in res.detail


def test_second_body_rejects_the_file():
    frames = bodies(motion(30))
    frames[5] = frames[5] + bodies(motion(1, seed=9), body_id=7)[0]
    res = refine(_file(frames))
    assert res.reason == "multi_body" and "frame 6" in res.detail
    assert not res.kept and len(res.frames) == 0


def test_empty_and_short_files():
    assert refine(_file([[], []])).reason == "empty"
    res = refine(_file(bodies(motion(MIN_FRAMES - 1))))
    assert res.reason == "too_short"
    assert refine(_file(bodies(motion(MIN_FRAMES)))).kept
    assert refine(_file(bodies(motion(8))), min_frames=8).kept


def _ghost(n: int) -> list[list[Body]]:
    """A flat, wide 'body' (a sensor ghost on a table): wider than tall."""
    pts = np.zeros((n, 25, 3))
    pts[..., 0] = np.linspace(-0.8, 0.8, 25)
    pts[..., 1] = np.linspace(0.0, 0.2, 25)
    pts[..., 2] = 2.0
    return bodies(pts, body_id=99)


def test_main_actor_recovers_a_file_with_a_ghost_body():
    actor = bodies(motion(40), body_id=1)
    ghost = _ghost(40)
    frames = [
        a + (g if 10 <= t < 30 else []) for t, (a, g) in enumerate(zip(actor, ghost, strict=True))
    ]
    assert refine(_file(frames)).reason == "multi_body"
    res = refine(_file(frames), main_actor=True)
    assert res.kept
    np.testing.assert_array_equal(res.joints, motion(40))
    # the ghost listed first in every frame: the slot follows the actor's bodyID
    swapped = [f[::-1] for f in frames]
    res = refine(_file(swapped), main_actor=True)
    assert res.kept and (res.slot[10:30] == 1).all()
    np.testing.assert_array_equal(res.joints, motion(40))


def test_main_actor_picks_the_more_moving_person():
    still = bodies(np.repeat(motion(1, seed=3), 40, axis=0), body_id=2)
    moving = bodies(motion(40, seed=4), body_id=1)
    frames = [s + m for s, m in zip(still, moving, strict=True)]
    res = refine(_file(frames), main_actor=True)
    assert res.kept and (res.slot == 1).all()


def test_noise_score_separates_jitter_from_normal_recordings():
    normal = [noise_score(motion(60, seed=s, jitter=0.004)) for s in range(5)]
    severe = [noise_score(motion(60, seed=s, jitter=0.04)) for s in range(5)]
    assert max(normal) < NOISE_THRESHOLD_CM < min(severe)
    assert noise_score(np.repeat(motion(1, jitter=0.0), 10, axis=0)) == 0.0
    res = refine(_file(bodies(motion(60, jitter=0.04))))
    assert res.reason == "noisy" and res.noise_cm > NOISE_THRESHOLD_CM
    assert refine(_file(bodies(motion(60, jitter=0.04))), noise_threshold=100.0).kept


def test_noise_score_ignores_one_swapped_limb():
    joints = motion(60, jitter=0.003)
    swapped = joints.copy()
    swapped[30, [5, 6, 7, 9, 10, 11]] = joints[30, [9, 10, 11, 5, 6, 7]]  # one L/R arm swap
    assert noise_score(swapped) < NOISE_THRESHOLD_CM


def test_exclusion_lists_match_by_basename(tmp_path):
    lst = tmp_path / "exclude.txt"
    lst.write_text(
        "# noisy scenes\n"
        "/mnt/nturgbd/nturgb+d_skeletons/S001C001P001R001A022.skeleton\n"
        "S002C001P003R002A023\n"
        "\n"
        "C:\\data\\S003C002P001R001A031.skeleton  # windows path\n"
    )
    assert load_exclusions([lst]) == {
        "S001C001P001R001A022", "S002C001P003R002A023", "S003C002P001R001A031",
    }  # fmt: skip
    with pytest.raises(InputFileError, match="missing.txt"):
        load_exclusions([tmp_path / "missing.txt"])


def test_split_is_seeded_per_class_and_ninety_ten():
    stems = [f"S001C001P{p:03d}R001A{a:03d}" for a in (22, 23) for p in range(1, 101)]
    classes = [0] * 100 + [1] * 100
    split = split_scenes(stems, classes, seed=0)
    assert len(split.test) == 20 and len(split.train) == 180
    assert sum(s.endswith("A022") for s in split.test) == 10
    assert set(split.train).isdisjoint(split.test) and set(split.train) | set(split.test) == set(
        stems
    )
    again = split_scenes(stems[::-1], classes[::-1], seed=0)  # input order does not matter
    assert again.test == split.test
    assert split_scenes(stems, classes, seed=1).test != split.test
    # one class's split does not depend on the other class being present
    only_a = split_scenes(stems[:100], classes[:100], seed=0)
    assert only_a.test == [s for s in split.test if s.endswith("A022")]
    # paper Table I: 592 kept scenes of A022 -> 59 test
    big = split_scenes([f"S{i:03d}" for i in range(592)], [0] * 592, seed=0)
    assert len(big.test) == 59 and len(big.train) == 533
    tiny = split_scenes(["a", "b"], [0, 0], seed=0)
    assert len(tiny.test) == 1 and len(tiny.train) == 1
