"""The stream's noise estimate (c3po.envs.sensor_noise): what it reads on clean motion capture
and on the same motion through the virtual Kinect, and that it is causal and streamable."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from c3po.data.align import align
from c3po.data.mocap_set import load_mocap_set, resolve_set
from c3po.data.virtual_kinect import capture_clip
from c3po.envs.sensor_noise import FLOOR_CM, WINDOW, SensorNoise, scene_noise


def _clips(count: int = 4) -> list[np.ndarray]:
    """``count`` clips of the shipped HDM05 set of 150 frames or more, spread over the set."""
    clips = [c.joints for c in load_mocap_set(resolve_set("hdm05")).clips if len(c.joints) >= 150]
    return [clips[i] for i in np.linspace(0, len(clips) - 1, count).round().astype(int)]


def _aligned(joints: np.ndarray) -> torch.Tensor:
    return torch.as_tensor(align(joints), dtype=torch.float32)


def test_clean_motion_capture_reads_far_below_the_virtual_kinect():
    clean, noisy = [], []
    for k, joints in enumerate(_clips()):
        take = capture_clip(joints, f"clip{k}", seed=0)[0]
        kinect = np.stack([frame[0].joints[:, :3] for frame in take.skeleton.frames])
        clean.append(float(SensorNoise()(_aligned(take.clean))[WINDOW:].median()))
        noisy.append(float(SensorNoise()(_aligned(kinect))[WINDOW:].median()))
    # log cm: clean clips a centimetre or less of third difference, the Kinect's several
    assert max(clean) < np.log(2.0) and min(noisy) > np.log(3.0)
    assert min(noisy) - max(clean) > 1.0


def test_streaming_in_any_chunks_gives_the_values_of_one_call():
    x = _aligned(_clips(1)[0][:150])
    whole = SensorNoise()(x)
    assert whole.shape == (150, 1)
    estimator = SensorNoise()
    chunks, start = [], 0
    for size in [1, 1, 2, 5, 31, 1, 60, 49]:
        chunks.append(estimator(x[start : start + size]))
        start += size
    torch.testing.assert_close(torch.cat(chunks), whole)
    # a reset starts a new stream: the same values again
    estimator.reset()
    torch.testing.assert_close(estimator(x), whole)


def test_the_estimate_is_causal_floored_and_rides_over_a_cut():
    x = _aligned(_clips(1)[0][:120])
    values = SensorNoise()(x)
    assert torch.all(values[:3] == np.log(FLOOR_CM))  # no third difference yet
    changed = x.clone()
    changed[80:] += 0.3  # a later frame changes nothing before it
    torch.testing.assert_close(SensorNoise()(changed)[:80], values[:80])
    # a jump (a cut between recordings) is three differences of the window's thirty
    assert float((SensorNoise()(changed)[90:] - values[90:]).abs().max()) < 0.2
    still = x[:1].expand(50, -1, -1)
    assert torch.all(SensorNoise()(still) == np.log(FLOOR_CM))


def test_training_frames_get_one_estimator_per_scene_in_frame_order():
    a, b = _aligned(_clips(2)[0][:60]), _aligned(_clips(2)[1][:40])
    x = torch.cat([a, b])
    scene = torch.cat([torch.zeros(60), torch.ones(40)]).long()
    frame = torch.cat([torch.arange(60), torch.arange(40)])
    perm = torch.randperm(100, generator=torch.Generator().manual_seed(0))
    got = scene_noise(x[perm], scene[perm], frame[perm])
    want = torch.cat([SensorNoise()(a), SensorNoise()(b)])
    torch.testing.assert_close(got, want[perm])


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match=r"\[T, 25, 3\]"):
        SensorNoise()(torch.zeros(4, 24, 3))
    with pytest.raises(ValueError, match="window"):
        SensorNoise(0)


def test_the_numpy_estimate_of_the_export_docs_is_the_estimator():
    """docs/export.md gives a robot's computer the estimate in numpy: it computes what
    SensorNoise computes, frame by frame."""
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "export.md").read_text()
    code = text[text.index("ARM = [") : text.index("sess = ort.InferenceSession")]
    scope = {"np": np}
    exec(code, scope)  # noqa: S102 - the documentation's own snippet
    x = _aligned(_clips(1)[0][:90])
    got = np.concatenate([scope["sensor_noise"](frame.numpy()) for frame in x])
    np.testing.assert_allclose(got, SensorNoise()(x).numpy(), atol=1e-5)
