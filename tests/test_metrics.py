"""The evaluation metrics (docs/baselines.md, "Metrics") on hand-made tensors with known answers."""

from __future__ import annotations

import math

import pytest
import torch

from c3po.objectives import metrics


def arm(upper_left, lower_left, upper_right, lower_right):
    """Keypoints [6, 3] built from the four segment vectors."""
    ls, rs = torch.tensor([0.0, 0.1, 0.0]), torch.tensor([0.0, -0.1, 0.0])
    le = ls + torch.tensor(upper_left)
    re = rs + torch.tensor(upper_right)
    return torch.stack(
        (ls, le, le + torch.tensor(lower_left), rs, re, re + torch.tensor(lower_right))
    )


def test_angle_errors_and_reward_stats():
    x, y, z = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]
    skel = arm(x, x, z, z).expand(2, 6, 3)
    robot = torch.stack((arm(x, y, z, z), arm(y, x, x, z)))
    err = metrics.angle_errors_deg(skel, robot)
    assert err.tolist() == [
        pytest.approx([0, 90, 0, 0], abs=1e-4),
        pytest.approx([90, 0, 90, 0], abs=1e-4),
    ]
    summary = metrics.angle_error_summary(skel, robot)
    assert summary["upper_left"] == pytest.approx(45.0, abs=1e-4)
    assert summary["mean"] == pytest.approx(270 / 8, abs=1e-4)
    r = metrics.frame_rewards(skel, robot)
    expected = [(3 + math.exp(-math.pi)) / 4, (2 + 2 * math.exp(-math.pi)) / 4]
    assert r.tolist() == pytest.approx(expected, abs=1e-6)
    stats = metrics.reward_stats(r)
    assert stats["mean"] == pytest.approx(sum(expected) / 2, abs=1e-6)
    assert stats["std"] == pytest.approx(abs(expected[0] - expected[1]) / 2, abs=1e-6)


def test_limit_violations():
    limits = torch.tensor([[-1.0, 1.0], [0.0, 0.5]])
    q = torch.tensor([[0.0, 0.2], [1.2, 0.2], [-1.0, 0.9], [2.0, -0.1]])
    v = metrics.limit_violations(q, limits)
    assert v["frames_frac"] == pytest.approx(0.75)
    assert v["count"] == 4
    assert v["max_rad"] == pytest.approx(1.0)


def test_smoothness_of_a_parabola_and_scene_boundaries():
    dt = 0.05
    t = torch.arange(10, dtype=torch.float64) * dt
    q = torch.stack((0.5 * 3.0 * t**2, torch.zeros_like(t)), -1)  # acceleration 3 and 0 rad/s^2
    s = metrics.smoothness(q, dt)
    assert s["acc_sq"] == pytest.approx((9.0 + 0.0) / 2, rel=1e-6)
    assert s["acc_rms"] == pytest.approx(math.sqrt(4.5), rel=1e-6)
    jumped = q.clone()
    jumped[5:] += 10.0  # a new scene starts at frame 5
    scenes = torch.tensor([0] * 5 + [1] * 5)
    assert metrics.smoothness(jumped, dt, scenes)["acc_sq"] == pytest.approx(4.5, rel=1e-6)
    assert metrics.smoothness(jumped, dt)["acc_sq"] > 1e4
    assert math.isnan(metrics.smoothness(q[:2], dt)["acc_sq"])


def test_low_pass():
    q = torch.tensor([[0.0], [1.0], [1.0]])
    out = metrics.low_pass(q, 0.9)
    assert out[:, 0].tolist() == pytest.approx([0.0, 0.1, 0.19])


def test_contact_counter_counts_robot_robot_contacts_only():
    import mujoco

    xml = """
    <mujoco>
      <worldbody>
        <geom type="plane" size="1 1 0.1"/>
        <body name="a" pos="0 0 0.5"><geom type="sphere" size="0.1"/></body>
        <body name="b" pos="0 0 0.5">
          <joint name="slide" type="slide" axis="1 0 0"/>
          <geom type="sphere" size="0.1"/>
        </body>
      </worldbody>
    </mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    counter = metrics.ContactCounter(model, [0])
    assert counter.count([0.05]) == 1  # the spheres overlap
    assert counter.count([0.5]) == 0
    s = counter.summary(torch.tensor([[0.05], [0.5], [0.1], [1.0]]))
    assert s["frames_frac"] == pytest.approx(0.5)
    assert s["mean_contacts"] == pytest.approx(0.5)
    # A model compiled without contacts (a fast servo model) is still counted, not changed.
    fast = mujoco.MjModel.from_xml_string(
        xml.replace("<worldbody>", '<option><flag contact="disable"/></option><worldbody>')
    )
    assert metrics.ContactCounter(fast, [0]).count([0.05]) == 1
    assert fast.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
