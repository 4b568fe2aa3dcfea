"""The registry of retargeting methods ``c3po eval`` and ``c3po compare`` can score.

One mapping, name -> :class:`MethodSpec`: the factory that builds the
:class:`~c3po.baselines.base.Method`, a one-line description (the commands' help is made from
it), what the method needs (nothing, a run folder, a run with a phase-1 or a phase-2
checkpoint), the robots it applies to, and whether ``c3po compare`` runs it by default.

Built in: ``analytic``, ``ik`` and ``oracle`` (:mod:`c3po.baselines`, docs/baselines.md),
``policy`` (a run's phase-2 policy, loaded through ``c3po.phase2.policy_method(run_dir,
robot)``) and a placeholder for ``latent_oracle`` (the per-frame reward maximum over a run's
robot latent), which Phase 2 provides.

Adding a method
---------------
Register it from any module that is imported before the registry is used::

    from c3po.evaluate.methods import register_method

    def latent_oracle(robot, run):                 # factory(robot, run: RunInfo | None) -> Method
        ...

    register_method(
        "latent_oracle", latent_oracle,
        "per-frame reward maximum over a run's robot latent (its frozen decoder)",
        requires="phase1", sees_target=True, replace=True,   # replaces the placeholder
    )

The modules named in :data:`PLUGINS` (``c3po.phase2``) are imported by the registry itself the
first time a method is built or the full list is needed (:func:`load_plugins`; a module that is
not part of the build is skipped), so ``c3po/phase2.py`` registers ``policy`` /
``latent_oracle`` by calling :func:`register_method` at import time, without any edit of the
command layer. The commands' ``--help`` lists the entries registered without plugins (the
placeholders stand for what Phase 2 will register), so ``c3po --help`` stays fast.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from c3po.errors import C3POError

if TYPE_CHECKING:
    from c3po.baselines.base import Method
    from c3po.evaluate.runs import RunInfo

#: Factory signature: the loaded robot and the run folder given with ``--run`` (or None).
Factory = Callable[[Any, "RunInfo | None"], "Method"]

#: What a method may need, beyond the robot: a run folder, or a run with that checkpoint.
REQUIREMENTS: tuple[str | None, ...] = (None, "run", "phase1", "phase2")

#: Modules that register methods when imported (see the module docstring).
PLUGINS: tuple[str, ...] = ("c3po.phase2",)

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
        unavailable: ``unavailable(run) -> str | None``: the one-line message saying why this
            build cannot build the method (None: it can), e.g. a loader that is not part of
            it; checked after :attr:`requires`, without building anything.
    """

    name: str
    factory: Factory
    description: str
    requires: str | None = None
    applies: Callable[[Any], bool] | None = None
    default: bool = True
    sees_target: bool = False
    latency_frames: int = 20
    unavailable: Callable[[RunInfo | None], str | None] | None = None

    @property
    def needs(self) -> str:
        """What the method needs, in words (``""`` when nothing beyond the robot)."""
        return _NEEDS.get(self.requires or "", "")

    def check(self, run: RunInfo | None) -> None:
        """A one-line error unless ``run`` meets :attr:`requires` and the build can load it."""
        if self.requires is not None and run is None:
            raise C3POError(f"--method {self.name}: needs --run DIR ({self.needs})")
        if self.requires in _CHECKPOINT and run is not None:
            phase, what, file = _CHECKPOINT[self.requires]
            if run.checkpoint(phase) is None:
                raise C3POError(
                    f"--run: {run.path}: {what} not available in this run (no {file}; "
                    f"--method {self.name} needs one)"
                )
        reason = self.unavailable(run) if self.unavailable is not None else None
        if reason is not None:
            raise C3POError(reason)

    def needs_met(self, run: RunInfo | None) -> bool:
        """True when ``run`` has what :attr:`requires` asks for."""
        if self.requires is None:
            return True
        if run is None:
            return False
        return self.requires == "run" or run.checkpoint(_CHECKPOINT[self.requires][0]) is not None


_REGISTRY: dict[str, MethodSpec] = {}
_plugins_loaded = False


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
    unavailable: Callable[[RunInfo | None], str | None] | None = None,
    replace: bool = False,
) -> MethodSpec:
    """Add a method to the registry (see :class:`MethodSpec` for the fields); returns its entry.

    A name already registered is an error unless ``replace`` (how a plugin takes over a
    placeholder); a replacing entry keeps the registry's order.
    """
    if not name or any(c in name for c in ", "):
        raise ValueError(f"register_method: {name!r} is not a method name")
    if requires not in REQUIREMENTS:
        raise ValueError(f"register_method: requires must be one of {REQUIREMENTS}")
    if name in _REGISTRY and not replace:
        raise ValueError(f"register_method: {name!r} is already registered (use replace=True)")
    spec = MethodSpec(
        name, factory, " ".join(description.split()), requires, applies, default, sees_target,
        latency_frames, unavailable,
    )  # fmt: skip
    _REGISTRY[name] = spec
    return spec


def load_plugins() -> None:
    """Import the modules of :data:`PLUGINS` once, so they register their methods."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for module in PLUGINS:
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise  # the plugin exists but one of its own imports is missing


def registry(plugins: bool = True) -> dict[str, MethodSpec]:
    """The registered methods by name, in registration order (a copy).

    ``plugins=False`` skips :func:`load_plugins` (for ``--help``: fast, placeholders shown).
    """
    if plugins:
        load_plugins()
    return dict(_REGISTRY)


def method_names(plugins: bool = True) -> list[str]:
    """The names of the registered methods."""
    return list(registry(plugins))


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


def default_methods(robot: Any, run: RunInfo | None, notes: list[str] | None = None) -> list[str]:
    """``c3po compare``'s methods: every default entry that applies to ``robot`` and whose
    needs ``run`` meets (the policy with a phase-2 run, analytic where the robot has a closed
    form, ik, oracle). An entry whose needs are met but which this build cannot load is left
    out, with the reason appended to ``notes``."""
    names = []
    for spec in registry().values():
        if not spec.default or (spec.applies is not None and not spec.applies(robot)):
            continue
        if not spec.needs_met(run):
            continue
        reason = spec.unavailable(run) if spec.unavailable is not None else None
        if reason is not None:
            if notes is not None:
                notes.append(f"{reason}; comparing without {spec.name}")
            continue
        names.append(spec.name)
    return names


def help_text(plugins: bool = False) -> str:
    """``name: description (needs ...)`` of every method, for the commands' ``--help``."""
    parts = []
    for spec in registry(plugins).values():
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


def _has_closed_form(robot: Any) -> bool:
    from c3po.baselines.analytic import has_closed_form

    return has_closed_form(robot)


def _policy_loader() -> Callable[[Any, Any], Method] | None:
    try:
        from c3po.phase2 import policy_method
    except ImportError:
        return None
    return policy_method


def _policy_unavailable(run: RunInfo | None) -> str | None:
    if _policy_loader() is None:
        where = f"--run: {run.path}: " if run is not None else "--method policy: "
        return where + (
            "phase-2 policy not available in this run (this build cannot load phase-2 checkpoints)"
        )
    return None


def _policy(robot: Any, run: RunInfo | None) -> Method:
    """The learned phase-2 policy of ``run``: ``c3po.phase2.policy_method(run_dir, robot)``."""
    load = _policy_loader()
    if run is None or load is None:
        raise C3POError(_policy_unavailable(run) or "--method policy: needs --run DIR")
    return load(run.path, robot)


def _latent_oracle_unavailable(run: RunInfo | None) -> str | None:
    return "--method latent_oracle: not part of this build (Phase 2 registers it)"


def _latent_oracle(robot: Any, run: RunInfo | None) -> Method:
    raise C3POError(str(_latent_oracle_unavailable(run)))


register_method(
    "policy", _policy, "the learned phase-2 policy of the run", requires="phase2",
    unavailable=_policy_unavailable,
)  # fmt: skip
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
    "latent_oracle", _latent_oracle,
    "per-frame reward maximum over the run's robot latent, provided by Phase 2",
    requires="phase1", default=False, sees_target=True, latency_frames=3,
    unavailable=_latent_oracle_unavailable,
)  # fmt: skip
