"""The registry of retargeting methods ``c3po eval`` and ``c3po compare`` can score.

One mapping, name -> :class:`MethodSpec`: the factory that builds the
:class:`~c3po.baselines.base.Method`, a one-line description (the commands' help is made from
it), what the method needs (nothing, a run folder, a run with a phase-1 or a phase-2
checkpoint), the robots it applies to, and whether ``c3po compare`` runs it by default.

Built in: ``analytic``, ``ik`` and ``oracle`` (:mod:`c3po.baselines`, docs/baselines.md),
``analytic_1e`` and ``ik_1e`` (the same fed the One Euro-filtered skeleton, parameters tuned
per robot on the training scenes: :mod:`c3po.baselines.one_euro`),
``policy`` (a run's phase-2 policy, :func:`c3po.policies.deployed.policy_method`), ``pretrained`` (the
policy shipped with the package for the robot, :func:`c3po.policies.pretrained.load_pretrained`; what
``--method policy`` means without ``--run``, :func:`policy_name`) and ``latent_oracle``
(the per-frame reward maximum over a run's robot latent,
:class:`c3po.baselines.latent_oracle.LatentOracle`).

Adding a method
---------------
Register it before the commands run (e.g. from your own script that then calls
``c3po.cli.main``)::

    from c3po.evaluate.methods import register_method

    def my_method(robot, run):                     # factory(robot, run: RunInfo | None) -> Method
        ...

    register_method("mine", my_method, "what it does, in one line", requires="phase1")
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from c3po.utils.errors import C3POError

if TYPE_CHECKING:
    from c3po.baselines.base import Method
    from c3po.evaluate.runs import RunInfo

#: Factory signature: the loaded robot and the run folder given with ``--run`` (or None).
Factory = Callable[[Any, "RunInfo | None"], "Method"]

#: What a method may need, beyond the robot: a run folder, or a run with that checkpoint.
REQUIREMENTS: tuple[str | None, ...] = (None, "run", "phase1", "phase2")

_NEEDS = {
    "run": "a run folder",
    "phase1": "a run with a phase-1 checkpoint",
    "phase2": "a run with a phase-2 checkpoint",
}
_CHECKPOINT = {
    "phase1": (1, "phase-1 model", "phase1.pt"),
    "phase2": (2, "phase-2 policy", "phase2.pt"),
}


@dataclass(frozen=True)
class MethodSpec:
    """One entry of the registry.

    Attributes:
        name: the name used by ``--method`` / ``--methods``, tables and JSON.
        factory: ``factory(robot, run) -> Method``; may raise a one-line :class:`C3POError`.
        description: one line for ``--help``.
        requires: None, ``"run"``, ``"phase1"`` or ``"phase2"`` (checked before the factory).
        applies: ``applies(robot) -> bool``, the robots the method works on (None: all);
            ``c3po compare`` leaves the method out elsewhere, ``c3po eval`` lets the factory
            say why it cannot run.
        default: part of ``c3po compare``'s default set where it applies and its needs are met.
        sees_target: the method is given the skeleton it is scored against
            (``--oracle-target``), not the raw one; only an oracle may.
        latency_frames: single-frame calls timed for the latency (slow methods: fewer).
    """

    name: str
    factory: Factory
    description: str
    requires: str | None = None
    applies: Callable[[Any], bool] | None = None
    default: bool = True
    sees_target: bool = False
    latency_frames: int = 20

    @property
    def needs(self) -> str:
        """What the method needs, in words (``""`` when nothing beyond the robot)."""
        return _NEEDS.get(self.requires or "", "")

    def check(self, run: RunInfo | None) -> None:
        """A one-line error unless ``run`` meets :attr:`requires`."""
        if self.requires is not None and run is None:
            raise C3POError(f"--method {self.name}: needs --run DIR ({self.needs})")
        if self.requires in _CHECKPOINT and run is not None:
            phase, what, file = _CHECKPOINT[self.requires]
            if run.checkpoint(phase) is None:
                raise C3POError(
                    f"--run: {run.path}: {what} not available in this run (no {file}; "
                    f"--method {self.name} needs one)"
                )

    def needs_met(self, run: RunInfo | None) -> bool:
        """True when ``run`` has what :attr:`requires` asks for."""
        if self.requires is None:
            return True
        if run is None:
            return False
        return self.requires == "run" or run.checkpoint(_CHECKPOINT[self.requires][0]) is not None


_REGISTRY: dict[str, MethodSpec] = {}


def register_method(
    name: str,
    factory: Factory,
    description: str,
    *,
    requires: str | None = None,
    applies: Callable[[Any], bool] | None = None,
    default: bool = True,
    sees_target: bool = False,
    latency_frames: int = 20,
    replace: bool = False,
) -> MethodSpec:
    """Add a method to the registry (see :class:`MethodSpec` for the fields); returns its entry.

    A name already registered is an error unless ``replace``; a replacing entry keeps the
    registry's order.
    """
    if not name or any(c in name for c in ", "):
        raise ValueError(f"register_method: {name!r} is not a method name")
    if requires not in REQUIREMENTS:
        raise ValueError(f"register_method: requires must be one of {REQUIREMENTS}")
    if name in _REGISTRY and not replace:
        raise ValueError(f"register_method: {name!r} is already registered (use replace=True)")
    spec = MethodSpec(
        name, factory, " ".join(description.split()), requires, applies, default, sees_target,
        latency_frames,
    )  # fmt: skip
    _REGISTRY[name] = spec
    return spec


def registry() -> dict[str, MethodSpec]:
    """The registered methods by name, in registration order (a copy)."""
    return dict(_REGISTRY)


def method_names() -> list[str]:
    """The names of the registered methods."""
    return list(_REGISTRY)


def get_method(name: str) -> MethodSpec:
    """The entry called ``name``; a one-line error listing the registry's names if none."""
    methods = registry()
    if name not in methods:
        raise C3POError(f"--method: unknown method {name!r} (have {', '.join(methods)})")
    return methods[name]


def build_method(name: str, robot: Any, run: RunInfo | None = None) -> Method:
    """The :class:`Method` called ``name`` for ``robot`` (``run``: the ``--run`` folder).

    Checks the entry's needs first, so a missing run or checkpoint is a one-line error that
    says what is missing.
    """
    spec = get_method(name)
    spec.check(run)
    return spec.factory(robot, run)


def check_names(names: list[str], option: str = "--methods") -> list[str]:
    """``names`` if every one is registered, else a one-line error naming the first unknown."""
    methods = registry()
    for name in names:
        if name not in methods:
            raise C3POError(f"{option}: unknown method {name!r} (have {', '.join(methods)})")
    return names


def default_methods(robot: Any, run: RunInfo | None) -> list[str]:
    """``c3po compare``'s methods: every default entry that applies to ``robot`` and whose
    needs ``run`` meets (the policy with a phase-2 run, analytic where the robot has a closed
    form, ik, oracle)."""
    return [
        spec.name
        for spec in _REGISTRY.values()
        if spec.default and (spec.applies is None or spec.applies(robot)) and spec.needs_met(run)
    ]


def help_text() -> str:
    """``name: description (needs ...)`` of every method, for the commands' ``--help``."""
    parts = []
    for spec in _REGISTRY.values():
        needs = f" (needs {spec.needs})" if spec.needs else ""
        parts.append(f"{spec.name}: {spec.description}{needs}")
    return "; ".join(parts)


# --------------------------------------------------------------------------------------------
# The built-in entries


def _baseline(name: str) -> Factory:
    def factory(robot: Any, run: RunInfo | None) -> Method:
        from c3po.baselines import make_method as make_baseline

        return make_baseline(name, robot)

    return factory


def _switched(robot: Any, run: RunInfo | None) -> Method:
    from c3po.policies.solver_prior import prior_method

    return prior_method("switched", robot)


def _one_euro(name: str) -> Factory:
    def factory(robot: Any, run: RunInfo | None) -> Method:
        from c3po.baselines import make_method as make_baseline
        from c3po.baselines.one_euro import filtered_method

        return filtered_method(make_baseline(name, robot), robot.name, name)

    return factory


def _has_closed_form(robot: Any) -> bool:
    from c3po.baselines.analytic import has_closed_form

    return has_closed_form(robot)


def _policy(robot: Any, run: RunInfo | None) -> Method:
    """The learned phase-2 policy of ``run`` (checked to hold ``phase2.pt``)."""
    from c3po.policies.deployed import policy_method

    return policy_method(run.path, robot)


def _pretrained(robot: Any, run: RunInfo | None) -> Method:
    """The policy shipped with the package for ``robot`` (checked to be for its joints)."""
    from c3po.policies.pretrained import load_pretrained

    return load_pretrained(robot)


def has_pretrained(robot: Any) -> bool:
    """True when a pretrained policy ships for a robot of this name (:mod:`c3po.policies.pretrained`)."""
    from c3po.policies.pretrained import available

    name = robot if isinstance(robot, str) else robot.name
    return name in available()


def policy_name(robot: Any, run: RunInfo | None) -> str:
    """What ``--method policy`` runs: the run's policy with ``--run``, else the pretrained
    policy where one ships for ``robot`` (a name or a robot), else ``policy`` (whose check then
    says it needs a run)."""
    if run is None and has_pretrained(robot):
        return "pretrained"
    return "policy"


def _latent_policy(kind: str) -> Factory:
    def factory(robot: Any, run: RunInfo | None) -> Method:
        from c3po.baselines.latent_oracle import LatentPolicy
        from c3po.policies.phase1_models import load_phase1

        return LatentPolicy(robot, load_phase1(run.checkpoint(1), robot), kind)

    return factory


def _latent_oracle(robot: Any, run: RunInfo | None) -> Method:
    """The per-frame reward maximum through ``run``'s frozen robot decoder."""
    from c3po.baselines.latent_oracle import LatentOracle
    from c3po.policies.phase1_models import load_phase1

    return LatentOracle(robot, load_phase1(run.checkpoint(1), robot))


register_method("policy", _policy, "the learned phase-2 policy of the run", requires="phase2")
register_method(
    "analytic", _baseline("analytic"),
    "closed-form arm angles (Shahverdi & Masouleh 2016), NAO and Pepper only",
    applies=_has_closed_form,
)  # fmt: skip
register_method("ik", _baseline("ik"), "differential IK with mink, warm-started")
register_method(
    "oracle", _baseline("oracle"),
    "per-frame reward maximum over the joint limits (not causal: sees its target)",
    sees_target=True, latency_frames=3,
)  # fmt: skip
register_method(
    "ik_reseeded", _baseline("ik_reseeded"),
    "ik whose arms restart from the closed form where it is better, NAO and Pepper only",
    applies=_has_closed_form, default=False,
)  # fmt: skip
register_method(
    "switched", _switched,
    "analytic on clean streams, ik_reseeded on noisy ones (by the stream's noise estimate), "
    "NAO and Pepper only",
    applies=_has_closed_form, default=False,
)  # fmt: skip
register_method(
    "analytic_1e", _one_euro("analytic"),
    "analytic fed the One Euro-filtered skeleton (parameters tuned per robot on training "
    "scenes)",
    applies=_has_closed_form, default=False,
)  # fmt: skip
register_method(
    "ik_1e", _one_euro("ik"),
    "ik fed the One Euro-filtered skeleton (parameters tuned per robot on training scenes)",
    default=False,
)  # fmt: skip
register_method(
    "latent_oracle", _latent_oracle,
    "per-frame reward maximum over the run's robot latent (not causal: sees its target)",
    requires="phase1", default=False, sees_target=True, latency_frames=3,
)  # fmt: skip
register_method(
    "mean_latent", _latent_policy("mean"),
    "the run's mean robot latent, decoded, every frame (the floor a policy must beat)",
    requires="phase1", default=False,
)  # fmt: skip
register_method(
    "random_latent", _latent_policy("random"),
    "a random robot latent per frame from the run's latent statistics, decoded",
    requires="phase1", default=False,
)  # fmt: skip
register_method(
    "pretrained", _pretrained,
    "the phase-2 policy shipped with c3po for the robot (docs/retarget.md; --method policy "
    "without --run)",
    applies=has_pretrained, default=False,
)  # fmt: skip
