"""The deployed policy as a plain-tensor step function, and its ONNX export (docs/export.md).

:class:`PolicyStep` is :class:`~c3po.envs.factory.RetargetPolicy` without TensorDict and
without hidden state: aligned skeletons ``[B, 25, 3]`` (and, for an actor with a history, the
last ``k`` frames' inputs ``[B, k, d]``; for a closed-loop actor, the measured joint state
``q [B, n]``; for an actor with a solver prior, the solver's command ``prior_q [B, n]``
(``[B, 2n]`` for a pair), and for
one that reads the sensor's noise, ``sensor_noise [B, 1]``, which the caller computes as c3po's
deployed policy does, :class:`~c3po.envs.sensor_noise.SensorNoise`) -> joint targets ``[B, n]``
(and the history for the next frame). It is made
from a ``RetargetPolicy`` (:meth:`PolicyStep.from_policy`) and runs that policy's own parts:
the skeleton encoder (``SkeletonEncoding.encode``), the actor's input features
(:func:`~c3po.envs.actor_io.frame_features`, :func:`~c3po.envs.actor_io.stack_history`,
:func:`~c3po.envs.actor_io.q_features`), the observation normalisation
(``ObservationNorm``'s own transform), the actor's mean network (the deterministic action of
the Gaussian policy, with its ``Standardize`` layer when it has one) and the action decoding's
:meth:`~c3po.envs.transforms.ActionDecoding.decode` (decoder, joint mask, clamp). So there is
one copy of each computation, and the step function is what a robot's computer runs.

:func:`export_onnx` writes it as ONNX (``torch.onnx.export``, the dynamo exporter; dynamic
batch size; metadata in ``metadata_props``) and :func:`check_onnx` runs the file with
onnxruntime against the torch path.

The history is explicit: the caller keeps ``history_out`` and passes it back with the next
frame. A history of NaN (:meth:`PolicyStep.initial_history`, or ``history=None`` in torch)
starts a stream: the first frame fills it, as ``RetargetPolicy`` does after ``reset()``;
a NaN row restarts that row's stream alone.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch
from torch import nn

from c3po.envs.actor_io import PolicyIO, frame_features, q_features, stack_history
from c3po.utils.errors import C3POError

if TYPE_CHECKING:
    from c3po.envs.factory import RetargetPolicy
    from c3po.robots.robot import Robot

SKELETON_INPUT = "skeleton"
HISTORY_INPUT = "history"
Q_INPUT = "q"
PRIOR_INPUT = "prior_q"
NOISE_INPUT = "sensor_noise"
COMMAND_OUTPUT = "q_cmd"
HISTORY_OUTPUT = "history_out"
DEFAULT_OPSET = 18
#: The largest difference (rad) between the ONNX file's commands and torch's that
#: :func:`check_onnx` accepts.
ONNX_TOLERANCE = 1e-4


def actor_mean(actor: nn.Module) -> nn.Module:
    """The network of a :func:`c3po.policies.actor.make_policy` actor that gives the deterministic
    action (the Gaussian's mean: ``AddStateIndependentNormalScale`` passes it through)."""
    from tensordict.nn import AddStateIndependentNormalScale

    try:
        head = actor.module[0].module  # ProbabilisticActor -> TensorDictModule -> Sequential
        net, scale = head[0], head[1]
    except (AttributeError, IndexError, TypeError, KeyError) as exc:
        raise ValueError(
            "actor: expected the Gaussian policy of c3po.policies.actor.make_policy "
            "(TensorDictModule(Sequential(net, AddStateIndependentNormalScale)))"
        ) from exc
    if not isinstance(scale, AddStateIndependentNormalScale):
        raise ValueError(f"actor: expected a state-independent scale after the net, got {scale}")
    return net


def plain_obs_norm(norm: nn.Module) -> nn.Module:
    """``ObservationNorm(standard_normal=True)``'s ``(x - loc) / scale`` as a
    :class:`c3po.policies.actor.Standardize` layer: the same numbers (its scale is at least the
    running statistics' eps, 1e-4, which is Standardize's floor), without the transform's
    tensor-valued mode flag, which ``torch.export`` cannot branch on."""
    from c3po.policies.actor import Standardize

    if not bool(norm.standard_normal):
        raise ValueError("obs_norm: expected a standard_normal ObservationNorm")
    if bool((norm.scale < 1e-4).any()):
        raise ValueError("obs_norm: a scale below 1e-4 (Standardize would floor it)")
    return Standardize(norm.loc.detach(), norm.scale.detach())


class PolicyStep(nn.Module):
    """One frame of the deployed policy on plain tensors (see the module docstring).

    ``forward(skeleton [B, 25, 3], history [B, k, d] | None, q [B, n] | None)`` ->
    ``(q_cmd [B, n], history_out [B, k, d] | None)``; ``history`` only when ``io.history > 0``
    (None or NaN: a new stream), ``q`` only when ``io.closed_loop``.
    """

    def __init__(
        self,
        io: PolicyIO,
        encoding: nn.Module,
        net: nn.Module,
        decoding: nn.Module,
        *,
        obs_norm: nn.Module | None = None,
        rest: torch.Tensor,
        scale: torch.Tensor,
        latent_dim: int,
    ) -> None:
        super().__init__()
        self.io = io
        self.encoding = encoding
        self.net = net
        self.decoding = decoding
        self.obs_norm = obs_norm
        self.register_buffer("rest", rest.float().clone())
        self.register_buffer("scale", scale.float().clone())
        self.latent_dim = int(latent_dim)

    @classmethod
    def from_policy(cls, policy: RetargetPolicy) -> PolicyStep:
        """The step function of a :func:`~c3po.envs.factory.make_inference` policy (its own
        modules, shared, not copied). A command filter (``command_filter``) is not part of it:
        filter the commands on the robot's side."""
        if policy.smoothing is not None:
            raise ValueError(
                "command_filter: the step function has no command filter; filter on the robot"
            )
        observation = policy.observation
        if observation is not None:
            rest, scale = observation.rest, observation.scale
        else:  # the paper's actor reads z_skel only: q's unit is unused
            rest = scale = torch.zeros(0)
        return cls(
            policy.io,
            policy.encoding,
            actor_mean(policy.actor),
            policy.decoding,
            obs_norm=None if policy.obs_norm is None else plain_obs_norm(policy.obs_norm),
            rest=rest,
            scale=scale,
            latent_dim=policy.encoding.vae.latent_dim,
        )

    @property
    def frame_dim(self) -> int:
        """``d``: one frame's actor input (7 for ``z_skel``, 18 for the keypoints, 42 with the
        hands and head)."""
        return self.io.frame_dim(self.latent_dim, self.n_joints)

    @property
    def n_joints(self) -> int:
        """``n``: the joint targets' size."""
        low = getattr(self.decoding, "low", None)
        return int(low.shape[0])

    @property
    def input_names(self) -> list[str]:
        """The inputs, in order: ``skeleton`` (+ ``history``) (+ ``q``) (+ ``prior_q``)
        (+ ``sensor_noise``)."""
        return (
            [SKELETON_INPUT]
            + ([HISTORY_INPUT] if self.io.history else [])
            + ([Q_INPUT] if self.io.closed_loop else [])
            + ([PRIOR_INPUT] if self.io.has_prior else [])
            + ([NOISE_INPUT] if self.io.noise_input else [])
        )

    @property
    def output_names(self) -> list[str]:
        """The outputs, in order: ``q_cmd`` (+ ``history_out``)."""
        return [COMMAND_OUTPUT] + ([HISTORY_OUTPUT] if self.io.history else [])

    def initial_history(self, batch: int = 1) -> torch.Tensor:
        """The history that starts a stream: NaN ``[batch, k, d]`` (the first frame fills it)."""
        return torch.full((batch, self.io.history, self.frame_dim), float("nan"))

    def features(
        self, skeleton: torch.Tensor, prior: torch.Tensor | None = None,
        noise: torch.Tensor | None = None,
    ) -> torch.Tensor:  # fmt: skip
        """This frame's actor input features ``[B, d]`` (before history and ``q``); the raw
        keypoints need no encoder pass; ``prior``: the solver's command (``io.prior``),
        ``noise``: the stream's noise estimate ``[B, 1]`` (``io.noise_input``)."""
        z = filtered = None
        if self.io.reads_encoder:
            z, filtered = self.encoding.encode(skeleton)
        if self.io.has_prior:
            if prior is None:
                raise ValueError(f"prior={self.io.prior}: the actor needs the solver's command")
            prior = q_features(prior.to(skeleton), self.rest, self.scale)
        if self.io.noise_input and noise is None:
            raise ValueError("noise_input: the actor needs the stream's noise estimate")
        return frame_features(self.io.actor_input, z, skeleton, filtered, prior, noise).float()

    def forward(
        self,
        skeleton: torch.Tensor,
        history: torch.Tensor | None = None,
        q: torch.Tensor | None = None,
        prior: torch.Tensor | None = None,
        noise: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        io = self.io
        features = self.features(skeleton, prior, noise if io.noise_input else None)
        parts, history_out = [features], None
        if io.history:
            fill = features.unsqueeze(-2).expand(*features.shape[:-1], io.history, -1)
            if history is None:
                history = fill
            else:
                history = history.to(features)
                history = torch.where(torch.isnan(history), fill, history)
            frames = stack_history(features, history)
            parts, history_out = [frames.flatten(-2)], frames[..., : io.history, :]
        if io.closed_loop:
            if q is None:
                raise ValueError("closed_loop: the actor needs the measured joint state q")
            parts.append(q_features(q.to(features), self.rest, self.scale))
        obs = torch.cat(parts, -1) if len(parts) > 1 else parts[0]
        if self.obs_norm is not None:
            obs = self.obs_norm(obs)
        command = self.decoding.decode(self.net(obs))
        return command, history_out


class _Graph(nn.Module):
    """:class:`PolicyStep` with positional tensor inputs and outputs (what ONNX exports)."""

    def __init__(self, step: PolicyStep) -> None:
        super().__init__()
        self.step = step

    def forward(self, *inputs: torch.Tensor) -> tuple[torch.Tensor, ...]:
        named = dict(zip(self.step.input_names, inputs, strict=True))
        command, history = self.step(
            named[SKELETON_INPUT], named.get(HISTORY_INPUT), named.get(Q_INPUT),
            named.get(PRIOR_INPUT), named.get(NOISE_INPUT),
        )  # fmt: skip
        return (command,) if history is None else (command, history)


def example_inputs(step: PolicyStep, batch: int = 2, seed: int = 0) -> tuple[torch.Tensor, ...]:
    """Random inputs in :attr:`PolicyStep.input_names` order: skeletons around a standing
    pose's scale (0.3 m), a history of earlier frames' features, in-limit joint states."""
    gen = torch.Generator().manual_seed(seed)
    skeleton = 0.3 * torch.randn(batch, 25, 3, generator=gen)
    out = [skeleton]
    low, high = step.decoding.low.float(), step.decoding.high.float()

    def joints(rows: int) -> torch.Tensor:
        return low + (high - low) * torch.rand(rows, len(low), generator=gen)

    def noise(rows: int) -> torch.Tensor:  # log cm: a clean stream's to a Kinect's
        return -2.0 + 4.5 * torch.rand(rows, 1, generator=gen)

    def commands(rows: int) -> torch.Tensor:  # one in-limit command per solver of the prior
        return torch.cat([joints(rows) for _ in step.io.prior_solvers], -1)

    if step.io.history:
        past = 0.3 * torch.randn(batch, step.io.history, 25, 3, generator=gen)
        rows = batch * step.io.history
        prior = commands(rows) if step.io.has_prior else None
        with torch.no_grad():
            feats = step.features(past.reshape(-1, 25, 3), prior,
                                  noise(rows) if step.io.noise_input else None)  # fmt: skip
        out.append(feats.reshape(batch, step.io.history, -1))
    if step.io.closed_loop:
        out.append(joints(batch))
    if step.io.has_prior:
        out.append(commands(batch))
    if step.io.noise_input:
        out.append(noise(batch))
    return tuple(out)


def metadata(step: PolicyStep, robot: Robot, opset: int) -> dict[str, str]:
    """The ``metadata_props`` of an exported file: robot, joint names, io options, shapes."""
    from c3po import __version__

    shapes = {SKELETON_INPUT: ["batch", 25, 3], COMMAND_OUTPUT: ["batch", step.n_joints]}
    if step.io.history:
        shapes[HISTORY_INPUT] = shapes[HISTORY_OUTPUT] = ["batch", step.io.history, step.frame_dim]
    if step.io.closed_loop:
        shapes[Q_INPUT] = ["batch", step.n_joints]
    if step.io.has_prior:
        shapes[PRIOR_INPUT] = ["batch", step.n_joints * len(step.io.prior_solvers)]
    if step.io.noise_input:
        shapes[NOISE_INPUT] = ["batch", 1]
    return {
        "robot": robot.name,
        "joint_names": json.dumps(list(robot.joint_names)),
        "actor_input": step.io.actor_input,
        "action": step.io.action,
        "history": str(step.io.history),
        "closed_loop": json.dumps(step.io.closed_loop),
        "prior": step.io.prior,
        "noise_input": json.dumps(step.io.noise_input),
        "frame_dim": str(step.frame_dim),
        "inputs": json.dumps(step.input_names),
        "outputs": json.dumps(step.output_names),
        "shapes": json.dumps(shapes),
        "history_start": "NaN" if step.io.history else "",
        "opset": str(opset),
        "c3po_version": __version__,
    }


def _require(module: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise C3POError(
            f"{module}: not installed; the ONNX export needs the 'export' extra "
            "(pip install 'c3po[export]')"
        ) from exc


def export_onnx(
    step: PolicyStep, path: str | Path, robot: Robot, *, opset: int = DEFAULT_OPSET
) -> Path:
    """Write ``step`` as an ONNX file (one graph, weights inside, dynamic batch size) with
    :func:`metadata`; returns the path."""
    import logging
    import warnings

    if step.encoding.sample and step.io.reads_encoder:
        raise C3POError(
            "phase1.latent=sample: the policy's input is a random draw at run time; "
            "export a run trained with phase1.latent=mean"
        )
    onnx = _require("onnx")
    _require("onnxscript")  # the dynamo exporter's op library
    path = Path(path)
    graph = _Graph(step).eval()
    inputs = example_inputs(step)
    batch = torch.export.Dim("batch", min=1)
    dynamic = tuple({0: batch} for _ in inputs)
    registration = logging.getLogger("torch.onnx._internal.exporter._registration")
    level = registration.level
    registration.setLevel(logging.ERROR)  # "torchvision is not installed. Skipping ..."
    try:
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the exporter's notes on its own internals
            program = torch.onnx.export(
                graph,
                inputs,
                input_names=step.input_names,
                output_names=step.output_names,
                opset_version=opset,
                dynamic_shapes=(dynamic,),
                dynamo=True,
                external_data=False,
                verbose=False,
            )
    finally:
        registration.setLevel(level)
    model = program.model_proto
    for key, value in metadata(step, robot, opset).items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.checker.check_model(model)
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(path))
    return path


def onnx_session(path: str | Path, threads: int = 1, optimize: bool = True) -> Any:
    """An onnxruntime CPU session of an exported file: ``threads`` intra-op threads (one
    inter-op), full graph optimisation unless ``optimize`` is False."""
    ort = _require("onnxruntime")
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.graph_optimization_level = (
        ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        if optimize
        else ort.GraphOptimizationLevel.ORT_DISABLE_ALL
    )
    return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


def run_stream(
    step: Any, inputs: list[tuple[torch.Tensor, ...]], onnx: Any = None
) -> list[torch.Tensor]:
    """The commands for consecutive frames (each ``inputs[t]`` in
    :attr:`PolicyStep.input_names` order, the history of ``inputs[0]`` starting the stream),
    the history carried from frame to frame: by ``step`` in torch, or by the onnxruntime
    session ``onnx``."""
    names = step.input_names
    history = None
    out = []
    for frame in inputs:
        named = dict(zip(names, frame, strict=True))
        if HISTORY_INPUT in named and history is not None:
            named[HISTORY_INPUT] = history
        if onnx is None:
            with torch.no_grad():
                command, history = step(
                    named[SKELETON_INPUT], named.get(HISTORY_INPUT), named.get(Q_INPUT),
                    named.get(PRIOR_INPUT), named.get(NOISE_INPUT),
                )  # fmt: skip
        else:
            got = onnx.run(None, {k: v.numpy() for k, v in named.items()})
            command = torch.from_numpy(got[0])
            history = torch.from_numpy(got[1]) if len(got) > 1 else None
        out.append(command)
    return out


def check_onnx(step: PolicyStep, path: str | Path, frames: int = 8, batch: int = 5) -> float:
    """The largest difference (rad) between the file's commands under onnxruntime and the
    torch step function's, over ``frames`` consecutive random frames of ``batch`` streams
    (the history carried by each; the first starts from NaN); a :class:`C3POError` above
    :data:`ONNX_TOLERANCE`."""
    session = onnx_session(path)
    inputs = []
    for t in range(frames):
        frame = list(example_inputs(step, batch, seed=t))
        if step.io.history and t == 0:
            frame[1] = step.initial_history(batch)
        inputs.append(tuple(frame))
    ours = run_stream(step, inputs)
    theirs = run_stream(step, inputs, onnx=session)
    diff = max(float((a - b).abs().max()) for a, b in zip(ours, theirs, strict=True))
    if not diff <= ONNX_TOLERANCE:  # NaN fails too
        raise C3POError(
            f"{path}: onnxruntime's commands differ from torch's by {diff:.3g} rad "
            f"(more than {ONNX_TOLERANCE:g})"
        )
    return diff


def load_step(run_dir: str | Path, robot: Robot) -> PolicyStep:
    """The step function of a run folder's phase-2 policy (:func:`c3po.policies.deployed.load_policy`)."""
    from c3po.policies.deployed import load_policy

    return PolicyStep.from_policy(load_policy(run_dir, robot).inference).eval()
