"""Recipes: YAML experiment descriptions validated against dataclass schemas.

A recipe names a robot, the phases to run and the options of each phase. Loading one merges,
in this order (later wins):

1. the schema defaults below (the paper's values, Sec. IV-V; docs/phase1.md lists them);
2. the fields set by the shortcuts ``budget``, ``ablation`` and ``value`` of the recipe files;
3. the recipe's ``base`` recipes, if it names any (``base: nao`` or ``base: [a, b]``);
4. the recipe file itself;
5. the fields set by the shortcuts given on the command line;
6. the ``key=value`` overrides of the command line (``phase1.epochs=3`` beats ``budget``).

A shortcut thus never beats a field written out in the same layer, so the resolved recipe a run
saves (shortcut keys and their expanded fields both present) reloads to the same recipe.

OmegaConf struct mode makes an unknown or mistyped key fail at load, naming the key and the
file (or "command line") it came from and the nearest known key; enumerations are checked with
the allowed values listed. Phase 2's options are grouped by concern, as BenchMARL separates its
axes: ``phase2.env`` (what is simulated and rewarded), ``phase2.model`` (the networks),
``phase2.ppo`` (the update and value estimator) and ``phase2.eval`` (evaluation only).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from c3po.policies.model_config import ModelConfig
from c3po.utils.errors import C3POError, InputFileError

if TYPE_CHECKING:
    from omegaconf import DictConfig

RECIPE_SUFFIX = ".yaml"


# Field metadata marking a setting that changes speed or reporting, not what a phase learns:
# such keys are left out of the phase's fingerprint (see c3po.train.run.RunContext), so changing
# them never voids a resume.
NOT_RESULT = {"result": False}
# Field metadata marking an option added after run folders were recorded: at its default it is
# left out of the fingerprint, so the folders made before it existed stay valid.
NEW_OPTION = {"omit_at_default": True}


@dataclass
class Phase1Config:
    """Phase 1, the two latent manifolds (paper Sec. IV-B; docs/phase1.md)."""

    epochs: int = 10
    batch_size: int = 128
    lr: float = 1e-4
    weight_decay: float = 1e-6
    beta: float = 0.0  # weight of the KL term; 0 is the authors' code (see docs/phase1.md)
    latent: str = "mean"  # run-time code: encoder mean, or a sample (the authors' choice)
    normalize: bool = False  # per-feature standardisation of the VAE inputs
    frames_per_class: int = 20000  # augmented robot reference frames per class
    noise: str = "gaussian"  # augmentation noise: gaussian (code) or uniform (paper)
    noise_scale: float = 0.05  # rad: sigma (gaussian) or half-width (uniform)
    test_fraction: float = 0.1  # robot frames held out for the reconstruction error
    max_skeleton_frames: int | None = None  # subset of the training skeletons (None: all)
    # The robot VAE (docs/walls.md, "The robot latent"): its latent size, and the share of its
    # training frames drawn uniformly within the joint limits instead of from the reference
    # motions (0: reference motions only, the paper's)
    robot_latent_dim: int = field(default=7, metadata=NEW_OPTION)
    joint_coverage: float = field(default=0.0, metadata=NEW_OPTION)
    # torch intra-op threads while training (1 is robust on shared CPUs)
    num_threads: int = field(default=1, metadata=NOT_RESULT)


@dataclass
class ServoRandomization:
    """``phase2.direct.servo_randomization``: windows played through a servo that differs from
    the model, as the evaluation's ``--servo-velocity/--servo-gain/--servo-latency`` make it
    (:class:`~c3po.robots.sim.ServoPerturbation`; docs/phase2.md, "Servo randomisation");
    ``phase2.env.servo_randomization``: the same for PPO's MuJoCo training environments.

    Each window (a batch row of ``phase2.direct.window`` frames; for the environments: each
    environment at each reset and each new scene of its stream) is perturbed with probability
    ``share``; a perturbed one draws its velocity-limit scale and its gain scale uniformly from
    ``velocity`` and ``gain`` (``[lo, hi]``) and its latency uniformly from 0 to ``latency``
    control steps. At the defaults (nominal ranges) nothing is perturbed."""

    share: float = 1.0  # of the windows; the others play through the model's servo
    velocity: list[float] = field(default_factory=lambda: [1.0, 1.0])
    gain: list[float] = field(default_factory=lambda: [1.0, 1.0])
    latency: int = 0  # the largest delay, in 50 ms steps

    @property
    def active(self) -> bool:
        """True when some window is played through a perturbed servo."""
        nominal = list(self.velocity) == [1.0, 1.0] and list(self.gain) == [1.0, 1.0]
        return self.share > 0 and not (nominal and self.latency == 0)


@dataclass
class EnvConfig:
    """Phase 2's environment: skeleton streams, simulation and reward (paper Sec. IV-C)."""

    num_envs: int = 8  # skeleton streams and simulated robots stepped together
    sim: str = "servo"  # servo (rate-limited position servo) | kinematic (targets reached)
    # raw | filtered (the paper's filtering path) | clean (the noise-free skeleton the dataset
    # holds beside the sensor's: phase2.algorithm=direct)
    reward_skeleton: str = "filtered"
    reward_lag: int = 0  # 0: score against frame t (default); 1: frame t+1 (authors' code)
    normalize_obs: bool = True  # running normalisation of actor and critic inputs
    reward_scaling: bool = False  # divide by the std of a running discounted return
    # PPO: each environment's servo perturbed, drawn at each reset and each new scene (the
    # evaluation environments never are)
    servo_randomization: ServoRandomization = field(
        default_factory=ServoRandomization, metadata=NEW_OPTION
    )


@dataclass
class PPOConfig:
    """Phase 2's PPO update and value estimator (paper Sec. V and the authors' script)."""

    estimator: str = "gae"  # a name of c3po.objectives.ESTIMATOR_NAMES
    n_steps: int = 1  # horizon of the n-step Monte-Carlo estimator (paper Eq. 12)
    gamma: float = 0.98
    lmbda: float = 0.95
    frames_per_batch: int = 2048  # rollout length, summed over the environments
    epochs: int = 5
    minibatch_size: int = 64
    clip_epsilon: float = 0.2
    actor_lr: float = 1e-4
    critic_lr: float = 2e-4
    adam_eps: float = 1e-5
    critic_coeff: float = 1.0
    entropy_coeff: float = 5e-3
    max_grad_norm: float = 0.5
    normalize_advantage: bool = True
    # frames of value-only updates before the actor moves (0: none, the paper); for a
    # warm-started actor, whose fresh critic would otherwise steer its first updates
    critic_warmup: int = field(default=0, metadata=NEW_OPTION)
    # what normalize_advantage standardises over: each minibatch (ClipPPOLoss's own) or the
    # whole rollout once per epoch (the authors' script)
    advantage_scope: str = field(default="minibatch", metadata=NEW_OPTION)
    # the precision of the minibatch losses' forward pass: float32, or bfloat16 autocast
    # (fast where the hardware has bfloat16 matrix units: CUDA, CPUs with AMX; docs/bench.md)
    autocast: str = field(default="none", metadata=NEW_OPTION)
    # torch.compile the loss (forward and backward): one graph, fewer small ops per minibatch;
    # the first update compiles for about a minute (docs/bench.md)
    compile: bool = field(default=False, metadata=NEW_OPTION)


@dataclass
class EvalConfig:
    """Phase 2's periodic evaluation (the held-out protocol of paper Table II)."""

    frames: int = 5000  # first frames of the class-interleaved test split
    every: int = 100_000  # training frames between evaluations (the last batch always)
    lowpass: float | None = None  # e.g. 0.9 for the authors' 0.9/0.1 command filter
    compare: bool = True  # end the run with a table of the policy against the baselines
    # with compare: a video of a held-out test scene retargeted by the policy (run_dir/media)
    video: bool = True
    video_frames: int = 120  # at most this many frames of the scene (4 s at 30 Hz)


@dataclass
class DirectConfig:
    """``phase2.algorithm=direct``: the reward backpropagated through the frozen decoder and the
    differentiable kinematics (kinematic, no servo): the yardstick of what the actor can reach."""

    epochs: int = 20  # passes over the training frames
    batch_size: int = 256
    lr: float = 3e-4
    # 0: per frame, kinematic; W > 1: windows of W consecutive frames played through a
    # differentiable model of the servo, backpropagated through time (needed by closed_loop)
    window: int = 0
    # with a window: some windows played through a servo that differs from the model
    servo_randomization: ServoRandomization = field(
        default_factory=ServoRandomization, metadata=NEW_OPTION
    )
    # train on at most this many training frames, whole scenes drawn with the seed (None: all)
    max_frames: int | None = field(default=None, metadata=NEW_OPTION)


@dataclass
class CollectorConfig:
    """How Phase 2 collects its rollouts (TorchRL collectors; docs/phase2.md, "Collectors").

    An execution choice, like ``num_threads``: left out of the phase's fingerprint, so a resumed
    run may switch it. ``async`` trains on rollouts collected with the weights of up to one
    update before (PPO's ratio uses the stored behaviour log-probabilities)."""

    kind: str = "single"  # single (in process) | multi_sync | async (worker processes)
    # worker processes: multi_sync splits phase2.env.num_envs over them; async gives each a full
    # set of num_envs environments and trains on whichever rollout is ready first
    workers: int = 1


@dataclass
class Phase2Config:
    """Phase 2, the latent mapping learned in simulation (paper Sec. IV-C)."""

    algorithm: str = "ppo"  # ppo (the paper) | direct (gradient yardstick, see DirectConfig)
    warm_start: str = "none"  # none (paper) | direct: PPO starts from the direct actor's weights
    frames: int = 1_000_000  # PPO training frames (environment steps over all streams)
    num_threads: int = field(default=1, metadata=NOT_RESULT)
    env: EnvConfig = field(default_factory=EnvConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    direct: DirectConfig = field(default_factory=DirectConfig)
    eval: EvalConfig = field(default_factory=EvalConfig, metadata=NOT_RESULT)
    collector: CollectorConfig = field(default_factory=CollectorConfig, metadata=NOT_RESULT)


@dataclass
class Phase3Config:
    """Phase 3, fine-tuning by direct teaching (paper Sec. IV-D, docs/phase3.md)."""

    frames_per_class: int = 512  # taught frames per class (the built-in teacher)
    teacher_noise: float = 1e-3  # variance of the human teaching error in Eq. 9
    # latent (the paper, Eq. 9-10) | joint (TeachMe's joint-space error) | unseen (that error on
    # the joints phase 2 cannot see only: wrists, head, hands)
    reward: str = "latent"
    frames: int = 100_000  # fine-tuning frames
    frames_per_batch: int = 256  # the rollout (PPO) or the batch (direct) of one update
    actor_lr: float = 2e-4
    critic_lr: float = 2e-4
    data: str | None = None  # ground-truth file; None: produced by the built-in teacher
    holdout: float = 0.2  # share of the taught scenes kept out of fine-tuning, for evaluation
    cyclic_input: bool = False  # the actor sees rho_s(psi_s(rho_s(x))) (paper: yes, z_skel actors)
    # None: the phase-2 input | keypoints_hands: a keypoints actor also sees the hands and head
    # (its first layer widened, the new inputs' weights starting at 0)
    actor_input: str | None = None
    retain: float = 0.0  # direct only: weight of the phase-2 reward on training frames (rehearsal)
    # the rehearsal on windows played through the servo model as phase 2 trains them
    # (phase2.direct.window, its servo_randomization), not on the commanded poses frame by frame
    retain_servo: bool = field(default=False, metadata=NEW_OPTION)
    # joint actions: the joints that move an arm keypoint keep the phase-2 actor's commands
    # (KeptJoints), and the taught postures fine-tune the others (wrists, head, hands) only
    keep_arms: bool = field(default=False, metadata=NEW_OPTION)
    evals: int = field(default=10, metadata=NOT_RESULT)  # evaluations over the fine-tuning


@dataclass
class WandbConfig:
    """Options for ``logger=wandb`` (passed inside TorchRL's ``wandb_kwargs``)."""

    project: str = "c3po"
    offline: bool = True  # no account needed
    entity: str | None = None
    group: str | None = None  # the runs' group (default: the recipe name; c3po grid: the cell)


@dataclass
class Recipe:
    """A complete, resolved experiment."""

    name: str = "unnamed"
    description: str = ""
    base: Any = None  # names of recipes merged underneath (str or list); resolved at load
    robot: str = "nao"  # robot name or path to a robot folder
    phases: list[int] = field(default_factory=lambda: [1, 2, 3])
    budget: str = "paper"  # smoke | quick | paper
    ablation: str | None = None  # shortcut for phase2.env.reward_skeleton + phase2.model.critic
    value: str | None = None  # shortcut for phase2.ppo.estimator + phase2.ppo.n_steps
    seed: int = 0
    data: str | None = None  # prepared dataset (.npz); None: the embedded synthetic set
    run_dir: str | None = None  # default: runs/<name>-s<seed>
    logger: str = "csv"  # csv | wandb
    resume: bool = False  # skip phases whose final checkpoint is valid for this recipe
    overwrite: bool = False  # allow reusing a run_dir that holds another run
    device: str = "cpu"
    wandb: WandbConfig = field(default_factory=WandbConfig)
    phase1: Phase1Config = field(default_factory=Phase1Config)
    phase2: Phase2Config = field(default_factory=Phase2Config)
    phase3: Phase3Config = field(default_factory=Phase3Config)


_GROUPS = ("phase1", "phase2", "phase3", "wandb")  # the recipe keys that hold option groups
PHASE_CONFIGS: dict[int, type] = {1: Phase1Config, 2: Phase2Config, 3: Phase3Config}

# Allowed values of the enumerated fields (dotted key -> values). The simulation modes and the
# value estimators come from the modules that implement them (imported on first use).
CHOICES: dict[str, tuple[str, ...]] = {
    "budget": ("smoke", "quick", "paper"),
    "ablation": ("raw_acyclic", "raw_cyclic", "filtered_acyclic", "filtered_cyclic"),
    "value": ("td0", "gae", "mc1", "mc3", "mc5"),
    "logger": ("csv", "wandb"),
    "device": ("cpu", "cuda"),
    "phase1.latent": ("mean", "sample"),
    "phase1.noise": ("gaussian", "uniform"),
    "phase2.algorithm": ("ppo", "direct"),
    "phase2.env.reward_skeleton": ("raw", "filtered", "clean"),
    "phase2.model.critic": ("acyclic", "cyclic"),
    "phase2.collector.kind": ("single", "multi_sync", "async"),
    "phase2.model.actor_input": (
        "z_skel",
        "keypoints",
        "filtered_keypoints",
        "keypoints_hands",
        "solver",
    ),
    "phase3.actor_input": ("keypoints_hands",),  # or null: the phase-2 input
    "phase2.model.action": ("latent", "joints", "residual"),
    "phase2.model.prior": (
        "none",
        "auto",
        "analytic",
        "ik",
        "ik_reseeded",
        "switched",
        "analytic+ik",
        "analytic+ik_reseeded",
    ),
    "phase2.warm_start": ("none", "direct"),
    "phase2.ppo.advantage_scope": ("minibatch", "rollout"),
    "phase2.ppo.autocast": ("none", "bfloat16"),
    "phase3.reward": ("latent", "joint", "unseen"),
}


def choices() -> dict[str, tuple[str, ...]]:
    """:data:`CHOICES` plus the enumerations owned by other modules."""
    from c3po.objectives.names import ESTIMATOR_NAMES
    from c3po.robots.names import SIM_MODES

    return {**CHOICES, "phase2.env.sim": SIM_MODES, "phase2.ppo.estimator": ESTIMATOR_NAMES}


KNOWN_PHASES = (1, 2, 3)

# budget=...: the fields each budget sets. Phase 1 trains with the paper's settings at every
# budget but smoke (about 40 s); quick (the robot recipes' default: a few minutes on a 2-core
# CPU) and paper differ in the phase-2 frames (200k against the paper's 1M).
BUDGETS: dict[str, dict[str, Any]] = {
    "smoke": {
        "phase1.epochs": 1,
        "phase1.frames_per_class": 500,
        "phase1.max_skeleton_frames": 2000,
        "phase2.frames": 8192,
        "phase2.ppo.frames_per_batch": 1024,
        "phase2.eval.frames": 500,
        "phase2.eval.every": 4096,
        "phase2.eval.video_frames": 40,
        "phase2.direct.epochs": 2,
        "phase2.direct.max_frames": 4096,
        "data": None,  # the embedded synthetic set: seconds, whatever the recipe trains on
        "phase3.frames": 1024,
        "phase3.frames_per_class": 64,
    },
    "quick": {"phase2.frames": 200_000, "phase3.frames": 20_000},
    "paper": {"phase2.frames": 1_000_000, "phase3.frames": 100_000},
}


def _ablation_fields(name: str) -> dict[str, Any]:
    skeleton, critic = name.split("_")
    return {"phase2.env.reward_skeleton": skeleton, "phase2.model.critic": critic}


def _value_fields(name: str) -> dict[str, Any]:
    from c3po.objectives.names import parse_value_shortcut

    estimator, n_steps = parse_value_shortcut(name)
    fields: dict[str, Any] = {"phase2.ppo.estimator": estimator}
    if n_steps is not None:
        fields["phase2.ppo.n_steps"] = n_steps
    return fields


def recipes_dir() -> Path:
    """Folder of the shipped recipe files (package data ``c3po.recipes``)."""
    return Path(str(resources.files("c3po.recipes")))


def available_recipes() -> dict[str, str]:
    """Shipped recipes: name -> one-line description (files starting with ``_`` are bases)."""
    found = {}
    for path in sorted(recipes_dir().glob(f"*{RECIPE_SUFFIX}")):
        if path.name.startswith("_"):
            continue
        raw = _read_yaml(path)
        desc = raw.get("description", "") if isinstance(raw, dict) else ""
        found[path.stem] = " ".join(str(desc).split())
    return found


def find_recipe(name_or_path: str | Path) -> Path:
    """A recipe name (shipped; any case: ``NAO`` is ``nao``) or a path to a YAML file -> its
    path. An unknown name is a one-line error that suggests the closest shipped one."""
    candidate = Path(name_or_path)
    text = str(name_or_path)
    if candidate.suffix not in (".yaml", ".yml") and "/" not in text:
        shipped = {path.stem.lower(): path for path in recipes_dir().glob(f"*{RECIPE_SUFFIX}")}
        match = shipped.get(text.lower())
        if match is not None and not match.name.startswith("_"):
            return match
        if match is not None and text == match.stem:  # a base (``_default``) by its exact name
            return match
    if candidate.suffix in (".yaml", ".yml") or candidate.is_file():
        if not candidate.is_file():
            raise C3POError(f"recipe file {candidate} does not exist")
        return candidate
    names = list(available_recipes())
    close = difflib.get_close_matches(text.lower(), names, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]}?" if close else ""
    raise C3POError(
        f"unknown recipe {text!r} (available: {', '.join(names) or 'none'}; or a .yaml path){hint}"
    )


def _read_yaml(path: Path) -> Any:
    from c3po.utils.yamlio import read_yaml

    return read_yaml(path) or {}


def schema_keys(schema: type | None = None, prefix: str = "") -> Iterator[str]:
    """Every dotted key of the recipe schema (groups and their fields), e.g. ``phase2.ppo.gamma``."""
    for f in dataclasses.fields(schema or Recipe):
        key = f"{prefix}{f.name}"
        yield key
        group = f.default_factory if f.default_factory is not dataclasses.MISSING else None
        if group is not None and dataclasses.is_dataclass(group):
            yield from schema_keys(group, f"{key}.")


def nearest_key(key: str) -> str | None:
    """The schema key closest to a mistyped ``key`` (``phase1.epoch`` -> ``phase1.epochs``)."""
    keys = list(schema_keys())
    found = difflib.get_close_matches(key, keys, n=1, cutoff=0.6)
    if not found:  # a field put in the wrong group: match its last part
        last = key.rsplit(".", 1)[-1]
        found = [k for k in keys if k.rsplit(".", 1)[-1] == last][:1]
    return found[0] if found else None


def _merge(base, other, source: str):
    """OmegaConf merge that turns schema violations into one-line errors naming ``source``."""
    from omegaconf import OmegaConf
    from omegaconf.errors import ConfigKeyError, OmegaConfBaseException

    try:
        return OmegaConf.merge(base, other)
    except ConfigKeyError as exc:
        key = str(exc.full_key or exc.key)
        hint = nearest_key(key)
        tip = f" (did you mean {hint!r}?)" if hint else ""
        raise C3POError(f"{source}: unknown recipe key {key!r}{tip}") from None
    except OmegaConfBaseException as exc:
        key = exc.full_key or exc.key
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise C3POError(f"{source}: bad value for {key!r}: {first}") from None


def _file_layers(path: Path, seen: tuple[Path, ...] = ()) -> list[tuple[Any, str]]:
    """The YAML layers of a recipe file, its bases first, as (config, source) pairs."""
    from omegaconf import OmegaConf

    path = path.resolve()
    if path in seen:
        raise InputFileError(path, "recipe 'base' chain loops back to this file")
    raw = _read_yaml(path)
    if not isinstance(raw, dict):
        raise InputFileError(path, "a recipe must be a mapping of keys to values")
    for group in _GROUPS:
        if group in raw and not isinstance(raw[group], dict):
            raise InputFileError(path, f"recipe key '{group}' must be a mapping of its options")
    bases = raw.pop("base", None)
    layers: list[tuple[Any, str]] = []
    for name in [bases] if isinstance(bases, str) else bases or []:
        base_path = path.parent / f"{name}{RECIPE_SUFFIX}"
        if not base_path.is_file():
            try:
                base_path = find_recipe(name)
            except C3POError as exc:
                raise InputFileError(path, f"recipe key 'base': {exc}") from None
        layers += _file_layers(base_path, (*seen, path))
    layers.append((OmegaConf.create(raw), str(path)))
    return layers


def parse_overrides(overrides: Sequence[str]) -> DictConfig:
    """``key=value`` strings -> an OmegaConf config (values parsed as YAML: ``[1,2]``, ``3``)."""
    from omegaconf import OmegaConf

    for item in overrides:
        key = item.split("=", 1)[0].strip()
        if "=" not in item or not key:
            raise C3POError(f"override {item!r} is not of the form key=value")
    try:
        cli = OmegaConf.from_dotlist(list(overrides))
    except Exception as exc:  # grammar errors of the dotlist parser
        raise C3POError(f"cannot parse overrides: {str(exc).splitlines()[0]}") from None
    if isinstance(cli.get("phases"), int):  # phases=1 means phases=[1]
        cli.phases = [cli.phases]
    return cli


def _lookup(cfg, dotted: str) -> Any:
    node = cfg
    for part in dotted.split("."):
        node = node[part]
    return node


def _fail(key: str, message: str) -> C3POError:
    return C3POError(f"recipe key {key!r}: {message}")


def _check_positive(cfg, keys: Sequence[str]) -> None:
    for key in keys:
        value = _lookup(cfg, key)
        if not 0 < value < math.inf:
            raise _fail(key, f"must be positive and finite, got {value}")


def _check_range(cfg, key: str, lo: float, hi: float, *, open_lo: bool = False) -> None:
    value = _lookup(cfg, key)
    below = value <= lo if open_lo else value < lo
    if below or value > hi or math.isnan(value):
        bracket = "(" if open_lo else "["
        raise _fail(key, f"must lie in {bracket}{lo:g}, {hi:g}], got {value}")


def _validate(cfg) -> None:
    for key, allowed in choices().items():
        value = _lookup(cfg, key)
        if value is not None and value not in allowed:
            raise _fail(key, f"{value!r} is not one of {', '.join(allowed)}")
    phases = list(cfg.phases)
    if not phases:
        raise _fail("phases", "at least one phase is needed")
    bad = [p for p in phases if p not in KNOWN_PHASES]
    if bad:
        raise _fail("phases", f"{bad[0]} is not a phase (1, 2 or 3)")
    if phases != sorted(set(phases)):
        raise _fail("phases", f"{phases} must be increasing without repeats")
    if cfg.seed < 0:
        raise _fail("seed", f"must be a non-negative integer, got {cfg.seed}")
    _validate_phase1(cfg)
    _validate_phase2(cfg)


def _validate_phase1(cfg) -> None:
    _check_positive(
        cfg,
        ("phase1.epochs", "phase1.batch_size", "phase1.frames_per_class", "phase1.num_threads",
         "phase1.lr"),
    )  # fmt: skip
    p1 = cfg.phase1
    if not 0.0 < p1.test_fraction < 1.0:
        raise _fail("phase1.test_fraction", "must lie in (0, 1)")
    for key in ("beta", "weight_decay", "noise_scale"):
        value = p1[key]
        if not 0.0 <= value < math.inf:
            raise _fail(f"phase1.{key}", f"must be >= 0 and finite, got {value}")
    if p1.max_skeleton_frames is not None and p1.max_skeleton_frames < 1:
        raise _fail("phase1.max_skeleton_frames", "must be positive (or null)")
    _check_positive(cfg, ("phase1.robot_latent_dim",))
    _check_range(cfg, "phase1.joint_coverage", 0.0, 1.0)


def _validate_phase2(cfg) -> None:
    _check_positive(
        cfg,
        ("phase2.frames", "phase2.num_threads", "phase2.env.num_envs", "phase2.model.hidden_size",
         "phase2.model.num_layers", "phase2.ppo.n_steps", "phase2.ppo.frames_per_batch",
         "phase2.ppo.epochs", "phase2.ppo.minibatch_size", "phase2.ppo.clip_epsilon",
         "phase2.ppo.actor_lr", "phase2.ppo.critic_lr", "phase2.ppo.adam_eps",
         "phase2.ppo.max_grad_norm", "phase2.eval.frames", "phase2.eval.every",
         "phase2.direct.epochs", "phase2.direct.batch_size", "phase2.direct.lr"),
    )  # fmt: skip
    _check_range(cfg, "phase2.ppo.gamma", 0.0, 1.0, open_lo=True)
    _check_range(cfg, "phase2.ppo.lmbda", 0.0, 1.0)
    _check_range(cfg, "phase2.ppo.critic_coeff", 0.0, math.inf)
    _check_range(cfg, "phase2.ppo.entropy_coeff", 0.0, math.inf)
    _check_range(cfg, "phase2.model.prior_bound", 0.0, math.inf)
    _check_range(cfg, "phase2.model.prior_gate", 0.0, math.inf)
    env, ppo = cfg.phase2.env, cfg.phase2.ppo
    if env.reward_lag not in (0, 1):
        raise _fail("phase2.env.reward_lag", f"must be 0 or 1, got {env.reward_lag}")
    if ppo.frames_per_batch % env.num_envs:
        raise _fail(
            "phase2.ppo.frames_per_batch",
            f"{ppo.frames_per_batch} is not a multiple of phase2.env.num_envs={env.num_envs}",
        )
    if ppo.critic_warmup < 0:
        raise _fail("phase2.ppo.critic_warmup", f"must be >= 0, got {ppo.critic_warmup}")
    _check_n_steps(cfg, "phase2.ppo.frames_per_batch", ppo.frames_per_batch, env.num_envs)
    if 3 in cfg.phases and cfg.phase2.algorithm == "ppo":  # phase 3's PPO rollout
        fpb3 = cfg.phase3.frames_per_batch
        _check_n_steps(cfg, "phase3.frames_per_batch", fpb3, math.gcd(env.num_envs, fpb3))
    if ppo.minibatch_size > ppo.frames_per_batch:
        raise _fail(
            "phase2.ppo.minibatch_size",
            f"{ppo.minibatch_size} exceeds phase2.ppo.frames_per_batch={ppo.frames_per_batch}",
        )
    _validate_collector(cfg)
    model, direct = cfg.phase2.model, cfg.phase2.direct
    if model.history < 0:
        raise _fail("phase2.model.history", f"must be >= 0, got {model.history}")
    if model.prior_familiar < 0:
        raise _fail("phase2.model.prior_familiar", f"must be >= 0, got {model.prior_familiar}")
    if model.prior_familiar and model.prior_replace:
        raise _fail("phase2.model.prior_familiar", "scales a correction: set it to 0 with "
                    "phase2.model.prior_replace")  # fmt: skip
    if model.ensemble < 1:
        raise _fail("phase2.model.ensemble", f"must be >= 1, got {model.ensemble}")
    if model.ensemble > 1 and cfg.phase2.algorithm != "direct":
        raise _fail("phase2.model.ensemble", "trains each member by the direct gradient: needs "
                    f"phase2.algorithm=direct (this recipe: {cfg.phase2.algorithm})")  # fmt: skip
    if direct.max_frames is not None and direct.max_frames < 1:
        raise _fail("phase2.direct.max_frames", "must be positive (or null)")
    if direct.window < 0 or direct.window == 1:
        raise _fail("phase2.direct.window", f"must be 0 or >= 2, got {direct.window}")
    direct_used = cfg.phase2.algorithm == "direct" or cfg.phase2.warm_start == "direct"
    if model.closed_loop and direct_used and direct.window == 0:
        raise _fail(
            "phase2.model.closed_loop",
            "a closed-loop direct-gradient actor trains on trajectories: set phase2.direct.window "
            "(e.g. 16)",
        )
    if model.prior != "none" and (cfg.phase2.algorithm != "direct" or model.action != "joints"):
        raise _fail(
            "phase2.model.prior",
            f"{model.prior}: a solver prior needs phase2.algorithm=direct and "
            f"phase2.model.action=joints (this recipe: {cfg.phase2.algorithm}, {model.action})",
        )
    if model.prior != "none" and model.prior_filter and model.history < 1:
        raise _fail(
            "phase2.model.prior_filter",
            "filters the solver's commands over the actor's frames: needs phase2.model.history "
            ">= 1",
        )
    if model.noise_input and (cfg.phase2.algorithm != "direct" or model.actor_input == "z_skel"):
        raise _fail(
            "phase2.model.noise_input",
            "the stream's noise estimate is computed by the direct-gradient trainer for a "
            "keypoint input: needs phase2.algorithm=direct and a keypoint actor_input "
            f"(this recipe: {cfg.phase2.algorithm}, {model.actor_input})",
        )
    if cfg.phase2.env.reward_skeleton == "clean" and cfg.phase2.algorithm != "direct":
        raise _fail(
            "phase2.env.reward_skeleton",
            "clean: scores the direct-gradient actor against the dataset's clean skeleton; "
            "needs phase2.algorithm=direct",
        )
    _validate_servo_randomization(cfg)
    if (
        3 in cfg.phases
        and cfg.phase3.retain_servo
        and cfg.phase3.retain > 0
        and not (cfg.phase2.algorithm == "direct" and direct.window)
    ):
        raise _fail(
            "phase3.retain_servo",
            "rehearses through the servo model as the direct-gradient actor trains: needs "
            "phase2.algorithm=direct and phase2.direct.window >= 2 (or phase3.retain=0)",
        )
    if 3 in cfg.phases and cfg.phase3.keep_arms and cfg.phase2.model.action != "joints":
        raise _fail(
            "phase3.keep_arms",
            f"keeps the phase-2 actor's joint commands on the arms: needs phase2.model.action="
            f"joints (this recipe's: {cfg.phase2.model.action})",
        )
    lowpass = cfg.phase2.eval.lowpass
    if lowpass is not None and not 0.0 <= lowpass < 1.0:
        raise _fail("phase2.eval.lowpass", f"must lie in [0, 1) (or null), got {lowpass}")


def _validate_servo_randomization(cfg) -> None:
    for group in ("direct", "env"):
        _validate_servo_ranges(cfg, group)


def _validate_servo_ranges(cfg, group: str) -> None:
    key = f"phase2.{group}.servo_randomization"
    rand = cfg.phase2[group].servo_randomization
    _check_range(cfg, f"{key}.share", 0.0, 1.0)
    for name in ("velocity", "gain"):
        bounds = list(rand[name])
        if len(bounds) != 2 or not 0 < bounds[0] <= bounds[1] < math.inf:
            raise _fail(f"{key}.{name}", f"must be [lo, hi] with 0 < lo <= hi, got {bounds}")
    if rand.latency < 0:
        raise _fail(f"{key}.latency", f"must be a whole number of steps >= 0, got {rand.latency}")
    active = ServoRandomization(share=rand.share, velocity=list(rand.velocity),
                                gain=list(rand.gain), latency=rand.latency).active  # fmt: skip
    if group == "env":
        if active and cfg.phase2.algorithm != "ppo":
            raise _fail(
                key,
                "perturbs the servo of PPO's training environments: needs phase2.algorithm=ppo "
                "(the direct-gradient actor: phase2.direct.servo_randomization)",
            )
        return
    direct_used = cfg.phase2.algorithm == "direct" or cfg.phase2.warm_start == "direct"
    if active and not (direct_used and cfg.phase2.direct.window):
        raise _fail(
            key,
            "perturbs the servo of the direct-gradient windows: needs phase2.algorithm=direct "
            "(or phase2.warm_start=direct) and phase2.direct.window >= 2",
        )


def _check_n_steps(cfg, key: str, frames: int, num_envs: int) -> None:
    """The n-step Monte-Carlo window (``phase2.ppo.n_steps``) must fit in each environment's
    rollout (``frames / num_envs`` steps): a longer one is cut short at every step, every step
    is masked and the update trains on nothing."""
    ppo = cfg.phase2.ppo
    steps = frames // max(num_envs, 1)
    if ppo.estimator == "mc" and ppo.n_steps > steps:
        raise _fail(
            "phase2.ppo.n_steps",
            f"{ppo.n_steps} exceeds the {steps} steps of each environment's rollout ({key}="
            f"{frames} over {num_envs} environments): every step would be masked",
        )


def _validate_collector(cfg) -> None:
    col, env, ppo = cfg.phase2.collector, cfg.phase2.env, cfg.phase2.ppo
    _check_positive(cfg, ("phase2.collector.workers",))
    if col.kind == "single" and col.workers != 1:
        raise _fail(
            "phase2.collector.workers",
            f"{col.workers} workers need phase2.collector.kind=multi_sync or async (kind=single)",
        )
    if col.kind == "multi_sync":
        for key, value in (("phase2.env.num_envs", env.num_envs),
                           ("phase2.ppo.frames_per_batch", ppo.frames_per_batch)):  # fmt: skip
            if value % col.workers:
                raise _fail(
                    key,
                    f"{value} is not a multiple of phase2.collector.workers={col.workers} "
                    "(multi_sync splits the environments and the rollout over the workers)",
                )


SHORTCUTS = ("budget", "ablation", "value")


def _shortcut_layer(cfg, keys: Sequence[str]):
    """The group fields that the shortcut keys ``keys`` of ``cfg`` stand for, as a config."""
    from omegaconf import OmegaConf

    fields: dict[str, Any] = {}
    for key in keys:
        value = cfg[key]
        if value is None:
            continue
        if value not in CHOICES[key]:
            raise C3POError(
                f"recipe key {key!r}: {value!r} is not one of {', '.join(CHOICES[key])}"
            )
        expand = {"budget": BUDGETS.get, "ablation": _ablation_fields, "value": _value_fields}
        fields.update(expand[key](value))
    return OmegaConf.from_dotlist([f"{k}={'null' if v is None else v}" for k, v in fields.items()])


def _default_value(f: dataclasses.Field) -> Any:
    """A schema field's default as the plain value a resolved recipe holds (a group: a dict)."""
    if f.default_factory is dataclasses.MISSING:
        return f.default
    made = f.default_factory()
    return dataclasses.asdict(made) if dataclasses.is_dataclass(made) else made


def result_settings(phase: int, group: dict[str, Any]) -> dict[str, Any]:
    """Phase ``phase``'s options (plain dict) without the keys its schema marks ``NOT_RESULT``."""

    def keep(schema: type, values: dict[str, Any]) -> dict[str, Any]:
        out = {}
        for f in dataclasses.fields(schema):
            if f.name not in values or f.metadata.get("result", True) is False:
                continue
            factory = f.default_factory if f.default_factory is not dataclasses.MISSING else None
            value = values[f.name]
            if f.metadata.get("omit_at_default") and value == _default_value(f):
                continue
            if factory is not None and dataclasses.is_dataclass(factory):
                value = keep(factory, value)
            out[f.name] = value
        return out

    return keep(PHASE_CONFIGS[phase], group)


def phase_config(recipe: DictConfig, phase: int) -> Any:
    """Phase ``phase``'s option group as its typed schema object (e.g. :class:`Phase2Config`)."""
    from omegaconf import OmegaConf

    return OmegaConf.to_object(recipe[f"phase{phase}"])


def load_recipe(name_or_path: str | Path, overrides: Sequence[str] = ()) -> DictConfig:
    """Load, compose, override and validate a recipe -> a struct-mode OmegaConf ``DictConfig``.

    Raises :class:`C3POError` (one line, naming the key and where it came from) on any
    unknown key, wrongly typed value or value outside its enumeration.
    """
    from omegaconf import OmegaConf

    path = find_recipe(name_or_path)
    schema = OmegaConf.structured(Recipe)
    OmegaConf.set_struct(schema, True)
    layers = _file_layers(path)
    files = schema
    for layer, source in layers:
        files = _merge(files, layer, source)
    # A shortcut sets its fields beneath the explicit fields of the layer that names it: the
    # recipe files' shortcuts beneath the files, the command line's beneath the command line.
    # So a resolved recipe (shortcut keys and their expanded fields both present) reloads as is.
    cfg = _merge(schema, _shortcut_layer(files, SHORTCUTS), "shortcuts")
    for layer, source in layers:
        cfg = _merge(cfg, layer, source)
    if "name" not in _read_yaml(path):
        cfg.name = path.stem
    cli = parse_overrides(overrides)
    probe = _merge(cfg, cli, "command line")
    given = [key for key in SHORTCUTS if key in cli]
    cfg = _merge(cfg, _shortcut_layer(probe, given), "shortcuts")
    cfg = _merge(cfg, cli, "command line")
    cfg.base = None
    _validate(cfg)
    return cfg


def to_yaml(cfg: DictConfig) -> str:
    """The resolved recipe as YAML text (what is printed at start and saved in the run)."""
    from omegaconf import OmegaConf

    return OmegaConf.to_yaml(cfg, resolve=True)


def to_dict(cfg: DictConfig) -> dict[str, Any]:
    """The resolved recipe as plain Python containers (for checkpoints and JSON)."""
    from omegaconf import OmegaConf

    return OmegaConf.to_container(cfg, resolve=True)
