"""Inference speed of the deployed policy: latency at batch 1 and batched throughput
(docs/bench.md, "Inference"; docs/export.md).

:func:`run` (``c3po bench --only inference``) builds the recipe's policy (``nao``: the default
actor, six arm keypoints of three frames -> joint targets, 3x512, with its ``Standardize``
layer; untrained weights of the right shapes, which do not change the cost, or a run's with
``run_dir``) and times each way of running it:

- ``policy``: :class:`~c3po.envs.factory.RetargetPolicy` (TensorDict, the transforms' own code;
  what ``c3po eval`` and ``c3po stream`` run);
- ``step``: the plain-tensor :class:`~c3po.deploy.export.PolicyStep`, eager, under
  ``torch.inference_mode``;
- an actor with a solver prior (the default recipe's) gets the rest pose as the solver's
  command (and one that reads the sensor's noise, 1 cm): these figures are the network's; the
  solver's and the estimate's own time come on top (``c3po eval`` reports the whole policy's
  latency, solver included);
- ``jit``: the same traced and frozen by ``torch.jit`` (``torch.jit.trace`` + ``freeze``);
- ``compiled`` (``compile=True`` only: 15-30 s of compilation): ``torch.compile``;
- ``onnx``: the exported file (:func:`~c3po.deploy.export.export_onnx`) under onnxruntime, one
  intra-op thread, every graph optimisation (``onnx_noopt``: none).

``*_latency_ms``: milliseconds per frame of single-frame calls (one stream, the history fed
back), median over repeats; ``*_frames_per_s``: frames/s of calls on ``batch`` streams at
once; ``*_over_policy``: the ratio to ``policy`` (above 1: faster); ``*_threads2``: two
threads (torch's or onnxruntime's) instead of one. The same figures follow for the actor at
another size (``other``, default the paper's 3x512: ``paper_*``; the robots' recipes use
2x256). Targets (deployment): latency under 0.5 ms, throughput over 100,000 frames/s.
"""

from __future__ import annotations

import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import torch

from c3po.bench.env import load_bench_recipe, phase1_models
from c3po.utils.threads import torch_threads

RECIPE = "nao"  # the default configuration (recipes/_default.yaml)
BATCH = 1024  # the best rate of the sweep in docs/bench.md (256-1024; 4096 falls out of cache)
PAPER_SIZE = (512, 3)  # hidden units, layers of the paper's actor (the comparison's)
LATENCY_TARGET_MS = 0.5
THROUGHPUT_TARGET = 100_000


def bench_policy(
    recipe: str = RECIPE,
    overrides: Sequence[str] = (),
    run_dir: str | Path | None = None,
    seed: int = 0,
) -> tuple[Any, Any]:
    """(the deployed policy (:func:`~c3po.envs.factory.make_inference`) of a run folder, or of
    the recipe's phase-2 model with untrained networks, and its robot). Without a run there is
    no observation normalisation (direct-trained actors have none; PPO's is one element-wise
    op)."""
    from c3po.envs import make_inference
    from c3po.envs.actor_io import PolicyIO
    from c3po.policies.actor import make_actor_net, make_policy
    from c3po.policies.deployed import load_policy
    from c3po.robots import load_robot
    from c3po.train.recipe import phase_config

    rec = load_bench_recipe(recipe, list(overrides))
    robot = load_robot(rec.robot)
    if run_dir is not None:
        return load_policy(run_dir, robot).inference, robot
    cfg = phase_config(rec, 2)
    models = phase1_models(robot, seed=seed)
    io = PolicyIO.of(cfg.model)
    in_dim = io.input_dim(models.skeleton.latent_dim, robot.n)
    out_dim = io.action_dim(models.robot.latent_dim, robot.n)
    standardize = cfg.algorithm == "direct" or cfg.warm_start == "direct"
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        net = make_actor_net(in_dim, out_dim, cfg.model, standardize=standardize)
    return make_inference(models, robot, make_policy(net, out_dim, cfg.model), io=io), robot


def median_seconds(fn: Callable[[], None], calls: int, repeats: int) -> float:
    """Median over ``repeats`` of the seconds per call of ``calls`` calls (after one warm-up)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - start) / calls)
    times.sort()
    return times[len(times) // 2]


class _Stream:
    """Calls one way of running the policy on consecutive frames, feeding its history back."""

    def __init__(self, run: Callable, frames: torch.Tensor, history: torch.Tensor | None):
        self.run, self.frames, self.history, self.t = run, frames, history, 0

    def __call__(self) -> None:
        x = self.frames[self.t % len(self.frames)]
        self.t += 1
        self.history = self.run(x, self.history)


def _given_inputs(step: Any, robot: Any) -> dict[str, torch.Tensor]:
    """The inputs ``[1, m]`` a caller computes beside the skeleton, by their graph names in the
    graph's order: a solver prior's command (the rest pose: the network's cost; the solver's
    is its own) and the stream's noise estimate (1 cm)."""
    from c3po.deploy.export import NOISE_INPUT, PRIOR_INPUT

    given = {}
    if step.io.has_prior:
        given[PRIOR_INPUT] = robot.rest.float().repeat(len(step.io.prior_solvers))[None]
    if step.io.noise_input:
        given[NOISE_INPUT] = torch.zeros(1, 1)
    return given


def _torch_runner(module: Callable, given: dict[str, torch.Tensor]) -> Callable:
    """``module(skeleton[, history][, prior_q][, sensor_noise])`` in the graph's input order."""

    def run(x: torch.Tensor, history: Any, commands: bool = False) -> Any:
        args = [x] + ([history] if history is not None else [])
        args += [v.expand(len(x), -1) for v in given.values()]
        with torch.inference_mode():
            out = module(*args)
        if commands:
            return out[0]
        return out[1] if history is not None else None

    return run


def _onnx_runner(session: Any, given: dict[str, torch.Tensor]) -> Callable:
    def run(x: torch.Tensor, history: Any, commands: bool = False) -> Any:
        feed = {"skeleton": x.numpy()}
        if history is not None:
            feed["history"] = history
        feed.update({k: v.expand(len(x), -1).numpy() for k, v in given.items()})
        out = session.run(None, feed)
        if commands:
            return out[0]
        return out[1] if history is not None else None

    return run


def _policy_runner(policy: Any, given: dict[str, torch.Tensor]) -> Callable:
    from c3po.deploy.export import NOISE_INPUT, PRIOR_INPUT

    keyword = {PRIOR_INPUT: "prior", NOISE_INPUT: "noise"}

    def run(x: torch.Tensor, history: Any, commands: bool = False) -> Any:
        out = policy(x, **{keyword[k]: v.expand(len(x), -1) for k, v in given.items()})
        return out if commands else history

    return run


def _frames(count: int, batch: int) -> torch.Tensor:
    """``[count, batch, 25, 3]`` aligned skeletons: the embedded test frames (protocol order),
    cycled over the batch's streams with a shift each."""
    from c3po.evaluate import protocol_stream

    raw = protocol_stream(frames=max(count, 200)).raw.float()
    index = (torch.arange(count)[:, None] + 7 * torch.arange(batch)[None, :]) % len(raw)
    return raw[index].contiguous()


def traced(step: Any) -> Any:
    """``torch.jit.trace`` + ``freeze`` of a step function's graph (the history input kept)."""
    from c3po.deploy.export import _Graph, example_inputs

    graph = _Graph(step).eval()
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the tracer's notes on Python-side shape checks
        return torch.jit.freeze(torch.jit.trace(graph, example_inputs(step)))


def _ratio_figures(figures: dict[str, float]) -> dict[str, float]:
    """``{way}_latency_over_policy`` (policy's ms / the way's) and
    ``{way}_throughput_over_policy`` (the way's frames/s / policy's): above 1 is faster."""
    out = {}
    for name, value in figures.items():
        if name.endswith("_latency_ms") and not name.startswith("policy_"):
            way = name.removesuffix("_latency_ms")
            out[f"{way}_latency_over_policy"] = figures["policy_latency_ms"] / value
        elif name.endswith("_frames_per_s") and not name.startswith("policy_"):
            way = name.removesuffix("_frames_per_s")
            out[f"{way}_throughput_over_policy"] = value / figures["policy_frames_per_s"]
    return out


def _check_same(name: str, run: Callable, step: Any, frames: torch.Tensor,
                given: dict[str, torch.Tensor]) -> None:  # fmt: skip
    """Stop when a compiled or exported way does not command what the step function does."""
    from c3po.deploy.export import NOISE_INPUT, PRIOR_INPUT

    k = step.io.history
    history = step.initial_history(frames.shape[1]) if k else None
    with torch.inference_mode():
        rows = {n: v.expand(frames.shape[1], -1) for n, v in given.items()}
        expected = step(frames[0], history, None, rows.get(PRIOR_INPUT), rows.get(NOISE_INPUT))[0]
    numpy = name.startswith("onnx")
    got = run(frames[0], history.numpy() if numpy and k else history, commands=True)
    got = torch.as_tensor(got)
    if not torch.allclose(got, expected, atol=1e-4, rtol=0):
        raise RuntimeError(f"inference bench: {name} differs from the step function")


def measure(
    policy: Any,
    robot: Any,
    *,
    batch: int = BATCH,
    latency_calls: int = 200,
    batch_calls: int = 10,
    repeats: int = 5,
    compile: bool = False,
    onnx: bool = True,
) -> dict[str, float]:
    """The latency and throughput figures of one open-loop policy (see the module docstring);
    each compiled or exported way is first checked against the step function."""
    import importlib.util

    from c3po.deploy.export import PolicyStep, _Graph, export_onnx, onnx_session

    step = PolicyStep.from_policy(policy).eval()
    if step.io.closed_loop:
        raise ValueError("inference bench: a closed-loop actor needs q; bench an open-loop one")
    given = _given_inputs(step, robot)
    runners: dict[str, Callable] = {
        "policy": _policy_runner(policy, given),
        "step": _torch_runner(_Graph(step).eval(), given),
        "jit": _torch_runner(traced(step), given),
    }
    if compile:
        graph = torch.compile(_Graph(step).eval(), dynamic=True)
        runners["compiled"] = _torch_runner(graph, given)
    folder = None
    if onnx and all(importlib.util.find_spec(m) for m in ("onnx", "onnxscript", "onnxruntime")):
        folder = tempfile.TemporaryDirectory()
        path = export_onnx(step, Path(folder.name) / "policy.onnx", robot)
        runners["onnx"] = _onnx_runner(onnx_session(path, threads=1), given)
        runners["onnx_noopt"] = _onnx_runner(onnx_session(path, threads=1, optimize=False), given)
        runners["onnx_threads2"] = _onnx_runner(onnx_session(path, threads=2), given)
    single, many = _frames(latency_calls, 1), _frames(batch_calls, batch)
    for name, run in runners.items():
        if name != "policy":
            _check_same(name, run, step, many, given)

    def history(n: int, name: str) -> Any:
        if not step.io.history:
            return None
        h = step.initial_history(n)
        return h.numpy() if name.startswith("onnx") else h

    figures: dict[str, float] = {}
    with torch_threads(1):
        for name, run in runners.items():
            if name.endswith("_threads2"):
                continue
            policy.reset()
            stream = _Stream(run, single, history(1, name))
            figures[f"{name}_latency_ms"] = 1e3 * median_seconds(stream, latency_calls, repeats)
        for name, run in runners.items():
            policy.reset()
            stream = _Stream(run, many, history(batch, name))
            figures[f"{name}_frames_per_s"] = batch / median_seconds(stream, batch_calls, repeats)
    with torch_threads(2):
        stream = _Stream(runners["step"], many, history(batch, "step"))
        seconds = median_seconds(stream, batch_calls, repeats)
        figures["step_threads2_frames_per_s"] = batch / seconds
    if folder is not None:
        folder.cleanup()
    return figures | _ratio_figures(figures)


def run(
    quick: bool = False,
    *,
    recipe: str = RECIPE,
    overrides: Sequence[str] = (),
    run_dir: str | Path | None = None,
    other: tuple[int, int] | None = PAPER_SIZE,
    compile: bool = False,
    batch: int | None = None,
    repeats: int | None = None,
) -> dict[str, float]:
    """The figures of the recipe's (or the run's) policy and, with ``other`` = (hidden units,
    layers), of the same actor at that size (``paper_*``: the paper's by default);
    ``compile`` adds ``torch.compile`` (recipe's actor only)."""
    repeats = repeats or (3 if quick else 5)
    kw = {
        "batch": batch or (256 if quick else BATCH),
        "latency_calls": 100 if quick else 200,
        "batch_calls": 5 if quick else 20,
        "repeats": repeats,
        "compile": compile,
    }
    figures = measure(*bench_policy(recipe, overrides, run_dir), **kw)
    if other is not None:
        hidden, layers = other
        sized = [*overrides, f"phase2.model.hidden_size={hidden}",
                 f"phase2.model.num_layers={layers}"]  # fmt: skip
        got = measure(*bench_policy(recipe, sized), **{**kw, "compile": False})
        figures |= {f"paper_{k}": v for k, v in got.items() if "_over_" not in k}
    return figures
