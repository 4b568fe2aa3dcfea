"""Names of the phase-2 value estimators, importable without TorchRL.

The recipe schema validates ``phase2`` options against these tuples; the estimators themselves
live in :mod:`c3po.objectives.value`, which imports TorchRL. See docs/value_estimators.md.
"""

from __future__ import annotations

from c3po.utils.errors import C3POError

#: Estimators selectable by name: TorchRL's TD(0) (paper Eq. 3), GAE (what the authors' code ran
#: as "TD"), TD(lambda), and the n-step Monte-Carlo estimator of paper Eq. 12.
ESTIMATOR_NAMES: tuple[str, ...] = ("td0", "gae", "tdlambda", "mc")

#: How the n-step MC estimator treats a window cut short by a truncation or the rollout end.
TAIL_MODES: tuple[str, ...] = ("mask", "truncate", "bootstrap")

#: Paper defaults (Sec. V "Learning Details"; lambda is the authors' GAE setting).
DEFAULT_GAMMA = 0.98
DEFAULT_LMBDA = 0.95
#: Default horizon of the n-step MC estimator: the best of Table II (n = 1 reproduces the
#: authors' released code, whose "n-step" returns reduce to the immediate reward).
DEFAULT_N_STEPS = 3


def parse_value_shortcut(value: str) -> tuple[str, int | None]:
    """Split a ``value=`` shortcut into ``(estimator, n_steps)``.

    ``"mc3"`` -> ``("mc", 3)``; ``"gae"`` -> ``("gae", None)`` (``n_steps`` only applies to
    ``mc``; a bare ``"mc"`` leaves it to the recipe). Anything else raises :class:`C3POError`.
    """
    text = str(value).strip().lower()
    if text in ESTIMATOR_NAMES:
        return text, None
    if text.startswith("mc") and text[2:].isdigit() and int(text[2:]) >= 1:
        return "mc", int(text[2:])
    raise C3POError(
        f"value={value!r}: expected one of {', '.join(ESTIMATOR_NAMES)} or mcN with N >= 1 "
        "(e.g. mc3)"
    )


def check_estimator_name(name: str) -> str:
    """Return ``name`` if it is a known estimator, else raise :class:`C3POError` listing them."""
    if name not in ESTIMATOR_NAMES:
        raise C3POError(
            f"unknown value estimator {name!r}: expected one of {', '.join(ESTIMATOR_NAMES)}"
        )
    return name
