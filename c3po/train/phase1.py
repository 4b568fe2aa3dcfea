"""Phase 1: the skeleton and robot-motion latent manifolds (paper Sec. IV-B).

Two VAEs are trained side by side, one epoch of each in turn:

- the skeleton VAE on the aligned training skeletons of the prepared dataset ([N, 25, 3] metres,
  flattened to 75);
- the robot-motion VAE on the robot's augmented reference motions ([M, n] radians), with a
  held-out fraction kept for the reconstruction error.

The runner :func:`run` is what ``c3po train RECIPE phases=[1]`` calls. The measuring functions
(:func:`skeleton_error_cm`, :func:`robot_error_deg`, :func:`denoising`, :func:`latent_stats`,
:func:`measure`) are reused by ``benchmarks/phase1_beta.py`` and by later phases.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch

from c3po.data.skeleton import ARM_KEYPOINTS
from c3po.policies.checkpoint import rng_state, set_rng_state
from c3po.policies.networks import (
    LATENT_DIM,
    VAE,
    robot_vae,
    skeleton_vae,
    vae_loss,
)
from c3po.utils.errors import C3POError
from c3po.utils.threads import torch_threads

if TYPE_CHECKING:
    from omegaconf import DictConfig

    from c3po.data.prepared import PreparedData
    from c3po.robots import Robot
    from c3po.train.recipe import Phase1Config
    from c3po.train.run import RunContext

# The scalars phase 1 logs: per epoch (step = epoch) and, at the end, the evaluation figures.
EPOCH_METRICS = (
    "train/loss_skeleton", "train/mse_skeleton", "train/kl_skeleton",
    "train/loss_robot", "train/mse_robot", "train/kl_robot", "perf/phase1_fps",
)  # fmt: skip
EVAL_METRICS = tuple(
    f"eval/{k}"
    for k in (
        "skeleton_err_cm", "robot_err_deg", "denoise_noisy_cm", "denoise_filtered_cm",
        "denoise_noisy_arm_cm", "denoise_filtered_arm_cm",
    )
)  # fmt: skip


@dataclass
class Phase1Data:
    """Training and test arrays of both networks (float32 tensors)."""

    skeleton_train: torch.Tensor  # [N, 75] aligned skeletons, metres
    skeleton_test: torch.Tensor  # [N_test, 75]
    skeleton_test_clean: torch.Tensor | None  # [N_test, 75] noise-free (synthetic data only)
    robot_train: torch.Tensor  # [M, n] joint angles, rad
    robot_test: torch.Tensor  # [M_test, n]
    angle_joints: list[int]  # joints measured in degrees (all but hand openings)


def _flat(x: Any) -> torch.Tensor:
    t = torch.as_tensor(x, dtype=torch.float32)
    return t.reshape(t.shape[0], -1)


def open_prepared(data: str | Path | None) -> PreparedData:
    """The prepared dataset ``data`` (None: the embedded synthetic set, generated on first use),
    checked to hold frames in both splits, as every phase needs."""
    from c3po.data.default import dataset_path
    from c3po.data.prepared import load_prepared

    prepared = load_prepared(dataset_path(data))
    for part, split in (("training", prepared.train), ("test", prepared.test)):
        if len(split) == 0:
            raise C3POError(
                f"{prepared.path}: the {part} split holds no frames "
                "(see the .rejected.txt written beside it by c3po data prepare)"
            )
    return prepared


def training_frames(recipe: Any, prepared: Any = None) -> dict[str, torch.Tensor]:
    """The training split's frames as the environment streams them: aligned skeletons
    ``[F, 25, 3]`` with their scene and frame indices, and ``"clean"``, the noise-free skeleton
    of the same frames, where the dataset holds it (the target of
    ``phase2.env.reward_skeleton=clean``; never an input), from the recipe's dataset or the
    already open ``prepared`` one."""
    split = (prepared if prepared is not None else open_prepared(recipe.data)).train
    frames = {
        "skeleton": torch.as_tensor(split.x, dtype=torch.float32),
        "scene": torch.as_tensor(split.scene, dtype=torch.int64),
        "frame": torch.as_tensor(split.frame, dtype=torch.int64),
    }
    if split.clean is not None:
        frames["clean"] = torch.as_tensor(split.clean, dtype=torch.float32)
    return frames


def load_skeletons(
    data: str | None, max_train: int | None = None, seed: int = 0
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
    """(train [N, 75], test [N_test, 75], test_clean or None) from a prepared dataset file."""
    prepared = open_prepared(data)
    train = _flat(prepared.train.x)
    if max_train is not None and max_train < train.shape[0]:
        g = torch.Generator().manual_seed(seed)
        train = train[torch.randperm(train.shape[0], generator=g)[:max_train]]
    clean = prepared.test.clean
    return train, _flat(prepared.test.x), None if clean is None else _flat(clean)


def split_frames(
    q: torch.Tensor, test_fraction: float, seed: int = 0
) -> tuple[torch.Tensor, torch.Tensor]:
    """A seeded random (train, test) split of the frames of ``q`` ``[M, n]``."""
    g = torch.Generator().manual_seed(seed)
    perm = torch.randperm(q.shape[0], generator=g)
    n_test = max(1, round(q.shape[0] * test_fraction))
    return q[perm[n_test:]], q[perm[:n_test]]


def load_data(recipe: DictConfig, robot: Robot) -> Phase1Data:
    """Both networks' data for a resolved recipe and a loaded robot."""
    cfg = recipe.phase1
    seed = int(recipe.seed)
    skel_train, skel_test, skel_clean = load_skeletons(recipe.data, cfg.max_skeleton_frames, seed)
    q_train, q_test = robot_frames(recipe, robot)
    hands = set(robot.groups.get("hand", []))
    return Phase1Data(
        skel_train, skel_test, skel_clean, q_train, q_test,
        [i for i in range(robot.n) if i not in hands],
    )  # fmt: skip


def robot_frames(recipe: DictConfig, robot: Robot) -> tuple[torch.Tensor, torch.Tensor]:
    """The robot VAE's training and held-out frames ``[M, n]`` for a resolved recipe: the
    augmented reference motions, split, with ``phase1.joint_coverage`` of the training frames'
    arms drawn within the limits."""
    from c3po.reference import reference_dataset

    cfg, seed = recipe.phase1, int(recipe.seed)
    q, _ = reference_dataset(
        robot,
        frames_per_class=int(cfg.frames_per_class),
        noise=str(cfg.noise),
        scale=float(cfg.noise_scale),
        seed=seed,
    )
    q_train, q_test = split_frames(torch.as_tensor(q, dtype=torch.float32), cfg.test_fraction, seed)
    return cover_joint_space(q_train, robot, float(cfg.joint_coverage), seed), q_test


def cover_joint_space(q: torch.Tensor, robot: Robot, share: float, seed: int = 0) -> torch.Tensor:
    """``q`` ``[M, n]`` with a ``share`` of its frames (seeded choice) replaced by arm postures
    drawn uniformly within the joint limits, the other joints (head, wrists, hands) kept from
    the replaced frame: the robot VAE then also covers the arm postures the reference motions
    never visit (``phase1.joint_coverage``; 0 returns ``q`` itself)."""
    count = round(q.shape[0] * share)
    if count == 0:
        return q
    g = torch.Generator().manual_seed(seed + 7919)
    rows = torch.randperm(q.shape[0], generator=g)[:count]
    arm = torch.as_tensor(robot.groups["arm"])
    out = q.clone()
    out[rows[:, None], arm] = robot.random_q(count, generator=g, dtype=q.dtype)[:, arm]
    return out


def make_models(
    num_joints: int, normalize: bool, data: Phase1Data | None = None,
    robot_latent_dim: int = LATENT_DIM,
) -> tuple[VAE, VAE]:  # fmt: skip
    """Fresh skeleton and robot VAEs (the robot's with a ``robot_latent_dim``-d latent),
    standardised on ``data`` when ``normalize``."""
    skel, rob = skeleton_vae(), robot_vae(num_joints, robot_latent_dim)
    if normalize and data is not None:
        skel.set_normalization(data.skeleton_train)
        rob.set_normalization(data.robot_train)
    return skel, rob


class VAETrainer:
    """Adam on MSE + beta * KL, one shuffled pass over the data per :meth:`epoch`."""

    def __init__(
        self, model: VAE, *, lr: float, weight_decay: float, batch_size: int, beta: float
    ) -> None:
        self.model = model
        self.device = next(model.parameters()).device  # the data moves there once per epoch
        self.batch_size = int(batch_size)
        self.beta = float(beta)
        self.optimizer = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=weight_decay)

    @classmethod
    def for_config(cls, model: VAE, cfg: Phase1Config) -> VAETrainer:
        """A trainer with a recipe's ``phase1`` step, weight decay, batch size and KL weight."""
        return cls(
            model, lr=cfg.lr, weight_decay=cfg.weight_decay, batch_size=cfg.batch_size,
            beta=cfg.beta,
        )  # fmt: skip

    def num_batches(self, n: int) -> int:
        return math.ceil(n / self.batch_size)

    def epoch(
        self,
        x: torch.Tensor,
        generator: torch.Generator,
        on_batch: Callable[[], Any] | None = None,
    ) -> dict[str, float]:
        """Train on every frame of ``x`` once; returns the frame-weighted mean loss, mse, kl."""
        self.model.train()
        x = x.to(self.device)
        perm = torch.randperm(x.shape[0], generator=generator).to(self.device)
        totals = torch.zeros(3, dtype=torch.float64, device=self.device)
        for start in range(0, x.shape[0], self.batch_size):
            batch = x[perm[start : start + self.batch_size]]
            loss, mse, kl = vae_loss(self.model, batch, beta=self.beta)
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            self.optimizer.step()
            totals += torch.stack([loss.detach(), mse, kl]).double() * batch.shape[0]
            if on_batch is not None:
                on_batch()
        loss, mse, kl = (totals / x.shape[0]).tolist()
        return {"loss": loss, "mse": mse, "kl": kl}


@torch.no_grad()
def skeleton_error_cm(
    vae: VAE, x: torch.Tensor, target: torch.Tensor | None = None, sample: bool = False,
    joints: list[int] | None = None,
) -> float:  # fmt: skip
    """Mean per-joint distance (cm) of psi_s(rho_s(x)) to ``target`` (default: ``x``)."""
    vae.eval()
    recon = vae.reconstruct(x, sample=sample).reshape(-1, 25, 3)
    ref = (x if target is None else target).reshape(-1, 25, 3)
    return joint_distance_cm(recon, ref, joints)


def joint_distance_cm(a: torch.Tensor, b: torch.Tensor, joints: list[int] | None = None) -> float:
    """Mean Euclidean distance (cm) between skeletons ``[N, 25, 3]``, over ``joints`` (or all)."""
    d = torch.linalg.vector_norm(a.reshape(-1, 25, 3) - b.reshape(-1, 25, 3), dim=-1)
    if joints is not None:
        d = d[:, joints]
    return float(d.mean() * 100.0)


@torch.no_grad()
def robot_error_deg(
    vae: VAE, q: torch.Tensor, joints: list[int] | None = None, sample: bool = False
) -> float:
    """Mean absolute joint error (degrees) of psi_r(rho_r(q)) over ``joints`` (or all)."""
    vae.eval()
    err = (vae.reconstruct(q, sample=sample) - q).abs()
    if joints is not None:
        err = err[:, joints]
    return float(torch.rad2deg(err.mean()))


@torch.no_grad()
def denoising(vae: VAE, noisy: torch.Tensor, clean: torch.Tensor) -> dict[str, float]:
    """The paper's filtering claim: distance to the clean skeleton before and after psi_s(rho_s).

    Returns mean per-joint distances (cm) of the noisy input and of its reconstruction to the
    clean skeleton, over all 25 joints and over the six arm joints (shoulders, elbows, wrists).
    """
    vae.eval()
    filtered = vae.reconstruct(noisy)
    arms = list(ARM_KEYPOINTS)
    return {
        "noisy_cm": joint_distance_cm(noisy, clean),
        "filtered_cm": joint_distance_cm(filtered, clean),
        "noisy_arm_cm": joint_distance_cm(noisy, clean, arms),
        "filtered_arm_cm": joint_distance_cm(filtered, clean, arms),
    }


@torch.no_grad()
def latent_stats(vae: VAE, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-dimension mean and std of the encoder means rho_r(q) (Phase 2's action space)."""
    vae.eval()
    z = vae.latent(q)
    return z.mean(0), z.std(0)


def evaluate(skel: VAE, rob: VAE, data: Phase1Data, sample: bool = False) -> dict[str, Any]:
    """All phase-1 figures on the test splits (see docs/phase1.md)."""
    figures: dict[str, Any] = {
        "skeleton_err_cm": skeleton_error_cm(skel, data.skeleton_test, sample=sample),
        "robot_err_deg": robot_error_deg(rob, data.robot_test, data.angle_joints, sample=sample),
    }
    if data.skeleton_test_clean is not None:
        figures.update(
            {
                f"denoise_{k}": v
                for k, v in denoising(skel, data.skeleton_test, data.skeleton_test_clean).items()
            }
        )
    mean, std = latent_stats(rob, data.robot_train)
    figures["robot_latent_mean"] = [round(v, 5) for v in mean.tolist()]
    figures["robot_latent_std"] = [round(v, 5) for v in std.tolist()]
    return figures


def fit(
    skel: VAE, rob: VAE, data: Phase1Data, cfg: Phase1Config, seed: int = 0, *, progress: bool = False,
    logger: Any = None, start_epoch: int = 0,
    trainers: tuple[VAETrainer, VAETrainer] | None = None,
    after_epoch: Callable[[int, tuple[VAETrainer, VAETrainer]], None] | None = None,
) -> list[dict[str, float]]:  # fmt: skip
    """Train both networks for ``cfg.epochs`` epochs (from ``start_epoch``); per-epoch stats.

    ``cfg`` is a recipe's ``phase1`` group (typed, or the DictConfig node). Shuffling is
    seeded per epoch, so a resumed run visits the data in the same order. Stops with a
    :class:`C3POError` if a loss stops being finite.
    """
    from c3po.train.loggers import log_metrics
    from c3po.utils.progress import progress as progress_display

    if trainers is None:
        trainers = (VAETrainer.for_config(skel, cfg), VAETrainer.for_config(rob, cfg))
    ts, tr = trainers
    per_epoch = ts.num_batches(len(data.skeleton_train)) + tr.num_batches(len(data.robot_train))
    bar = progress_display(
        total=per_epoch * (cfg.epochs - start_epoch), desc="phase 1", unit="batch",
        enabled=progress,
    )  # fmt: skip
    history = []
    with torch_threads(cfg.num_threads):
        try:
            for epoch in range(start_epoch, cfg.epochs):
                t0 = time.perf_counter()
                g = torch.Generator().manual_seed(seed * 1009 + epoch)
                s = ts.epoch(data.skeleton_train, g, bar.update)
                r = tr.epoch(data.robot_train, g, bar.update)
                elapsed = time.perf_counter() - t0
                for name, stats in (("skeleton", s), ("robot", r)):
                    if not all(math.isfinite(v) for v in stats.values()):
                        raise C3POError(
                            f"phase 1: the {name} VAE loss is not finite at epoch {epoch + 1} "
                            "(lower phase1.lr or phase1.beta, or check the data)"
                        )
                frames = len(data.skeleton_train) + len(data.robot_train)
                row = {
                    "train/loss_skeleton": s["loss"], "train/mse_skeleton": s["mse"],
                    "train/kl_skeleton": s["kl"], "train/loss_robot": r["loss"],
                    "train/mse_robot": r["mse"], "train/kl_robot": r["kl"],
                    "perf/phase1_fps": frames / max(elapsed, 1e-9),
                }  # fmt: skip
                log_metrics(logger, row, step=epoch + 1)
                bar.set_postfix(skel=f"{s['loss']:.2e}", robot=f"{r['loss']:.2e}")
                history.append(row)
                if after_epoch is not None:
                    after_epoch(epoch, trainers)
        finally:
            bar.close()
    return history


def _models_state(skel: VAE, rob: VAE) -> dict[str, Any]:
    return {
        "skeleton_vae": {"spec": skel.spec.to_dict(), "state_dict": skel.state_dict()},
        "robot_vae": {"spec": rob.spec.to_dict(), "state_dict": rob.state_dict()},
    }


def run(ctx: RunContext) -> dict[str, Any]:
    """Phase-1 runner for :func:`c3po.train.run.train`: train, evaluate, write ``phase1.pt``.

    A partial checkpoint after every epoch lets ``resume=true`` continue an interrupted run.
    """
    from c3po.train.loggers import log_metrics, trim_scalars

    robot = ctx.robot
    cfg: Phase1Config = ctx.config(1)
    data = load_data(ctx.recipe, robot)
    skel, rob = make_models(robot.n, cfg.normalize, data, cfg.robot_latent_dim)
    device = torch.device(ctx.recipe.device)  # training there; evaluated and saved on the CPU
    skel, rob = skel.to(device), rob.to(device)
    trainers = (VAETrainer.for_config(skel, cfg), VAETrainer.for_config(rob, cfg))
    start_epoch = 0
    partial = ctx.load_partial(1)
    if partial is not None:
        state, progress = partial
        skel.load_state_dict(state["skeleton_vae"]["state_dict"])
        rob.load_state_dict(state["robot_vae"]["state_dict"])
        for t, key in zip(trainers, ("skeleton_opt", "robot_opt"), strict=True):
            t.optimizer.load_state_dict(state[key])
        set_rng_state(state["rng"])
        start_epoch = int(progress["epoch"]) + 1
        print(f"phase 1: resuming after epoch {start_epoch}", flush=True)

    trim_scalars(ctx.run_dir, EPOCH_METRICS + EVAL_METRICS, after_step=start_epoch)

    def save_partial(epoch: int, trainers: tuple[VAETrainer, VAETrainer]) -> None:
        state = _models_state(skel, rob)
        state.update(
            skeleton_opt=trainers[0].optimizer.state_dict(),
            robot_opt=trainers[1].optimizer.state_dict(),
            rng=rng_state(),
        )
        ctx.save_partial(1, state, {"epoch": epoch})

    t0 = time.perf_counter()
    history = fit(
        skel, rob, data, cfg, ctx.seed, progress=ctx.progress, logger=ctx.logger,
        start_epoch=start_epoch, trainers=trainers, after_epoch=save_partial,
    )  # fmt: skip
    train_seconds = time.perf_counter() - t0
    skel, rob = skel.cpu(), rob.cpu()
    figures = evaluate(skel, rob, data, sample=cfg.latent == "sample")
    log_metrics(
        ctx.logger,
        {f"eval/{k}": v for k, v in figures.items() if isinstance(v, float)},
        step=int(cfg.epochs),
    )
    figures.update(
        final_loss_skeleton=history[-1]["train/loss_skeleton"] if history else None,
        final_loss_robot=history[-1]["train/loss_robot"] if history else None,
        train_seconds=round(train_seconds, 3),
        skeleton_train_frames=len(data.skeleton_train),
        robot_train_frames=len(data.robot_train),
    )
    mean, std = latent_stats(rob, data.robot_train)
    state = _models_state(skel, rob)
    state.update(latent=str(cfg.latent), robot_latent_mean=mean, robot_latent_std=std)
    ctx.save_phase(1, state, figures)
    return figures


def measure(
    recipe: DictConfig,
    robot: Robot,
    betas: Sequence[float] = (0.0, 1e-3, 1e-2),
    normalize: Sequence[bool] = (False,),
    progress: bool = False,
) -> list[dict[str, Any]]:
    """Train phase 1 for each beta (and normalisation choice) and return the figures of each.

    The data are loaded once; each configuration starts from the same seed.
    """
    from omegaconf import OmegaConf

    base = recipe.phase1
    data = None
    rows = []
    for norm in normalize:
        for beta in betas:
            cfg = OmegaConf.merge(base, {"beta": float(beta), "normalize": bool(norm)})
            if data is None:
                data = load_data(recipe, robot)
            torch.manual_seed(int(recipe.seed) + 1000)
            skel, rob = make_models(robot.n, norm, data, int(base.robot_latent_dim))
            t0 = time.perf_counter()
            fit(skel, rob, data, cfg, int(recipe.seed), progress=progress)
            row = {
                "beta": float(beta),
                "normalize": bool(norm),
                "train_seconds": time.perf_counter() - t0,
            }
            row.update(evaluate(skel, rob, data))
            rows.append(row)
    return rows
