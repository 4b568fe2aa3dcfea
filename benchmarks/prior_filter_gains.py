"""The gains a run's filtered solver prior learned (``phase2.model.prior_filter``, docs/phase2.md,
"Solver prior"), as a function of the stream's noise estimate.

    python benchmarks/prior_filter_gains.py RUN_DIR [--phase 2|3] [--noise 0.2,0.5,1,2,4,8]

For each noise level (cm of the arm keypoints' third difference, what
:class:`~c3po.envs.sensor_noise.SensorNoise` reads: 0.3-2 on motion capture, 4-10 through a
Kinect) it prints, per joint the arm reward sees, the gain of each history frame: the share of the
command's last change added to it (positive: the command is led ahead of the servo's lag;
negative: it is smoothed). Prints one Markdown table.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import torch


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--phase", type=int, choices=(2, 3), default=None,
                        help="the checkpoint (default: the one the run deploys)")  # fmt: skip
    parser.add_argument("--noise", default="0.2,0.5,1,2,4,8", help="noise levels, cm")
    args = parser.parse_args()

    from c3po.envs.actor_io import seen_joints
    from c3po.policies.actor import PriorResidual, actor_from_state, members
    from c3po.policies.checkpoint import load_checkpoint
    from c3po.policies.deployed import latest_policy_phase
    from c3po.robots import load_robot

    phase = args.phase or latest_policy_phase(args.run)
    ckpt = load_checkpoint(args.run / f"phase{phase}.pt", kind=f"phase{phase}")
    _, net = actor_from_state(ckpt.state)
    actors = members(net)  # an ensemble's command is the mean of its members': so are its gains
    if not all(isinstance(m, PriorResidual) and m.filter is not None for m in actors):
        raise SystemExit(f"{args.run}: phase {phase}'s actor has no filtered prior")
    robot = load_robot(ckpt.robot)
    joints = [i for i, seen in enumerate(seen_joints(robot).tolist()) if seen]
    filt = actors[0].filter
    levels = [float(v) for v in args.noise.split(",")]
    names = [robot.joint_names[i] for i in joints]
    print("| noise (cm) | frame back | " + " | ".join(names) + " |")
    print("|---:|---:|" + "---:|" * len(names))
    for cm in levels:
        x = torch.zeros(1, filt.frame_dim * (filt.taps + 1))
        x[0, filt.frame_dim - 1] = math.log(cm)
        with torch.no_grad():
            gains = torch.stack([m.filter.gain(x)[0] for m in actors]).mean(0)
        for tap in range(filt.taps):
            cells = " | ".join(f"{float(gains[tap, i]):+.2f}" for i in joints)
            print(f"| {cm:g} | {tap + 1} | {cells} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
