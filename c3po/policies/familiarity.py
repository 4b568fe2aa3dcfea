"""How familiar a pose is to a trained actor: the distance of the solver's command to the
nearest of a few hundred prototypes of the training frames' commands.

A correction a network learned on the training motions reads the sensor's errors pose by
pose; on poses it never saw it extrapolates, and through a noisy sensor it then did worse than
the solver it corrects (docs/phase2.md, "Familiar poses"). :class:`PoseFamiliarity` measures
how far a command is from those the network trained on, in the actor's joint units
(``(q - rest) / scale``), so that :class:`~c3po.policies.actor.PriorResidual` applies the
correction where the pose is familiar and leaves the (filtered) solver alone where it is not.

The prototypes are the centres of k-means over the training frames' distinct commands (at
most 60,000 of them, drawn with the seed; :meth:`PoseFamiliarity.fit`, deterministic). The
familiarity is 1 up to the 90th percentile ``lo`` of those commands' own distances to their
nearest centre, 0 from the 99th ``hi`` on, linear between.
"""

from __future__ import annotations

import torch
from torch import nn

#: The quantiles of the training frames' distances where the familiarity starts to fall and
#: where it reaches zero.
LO_QUANTILE, HI_QUANTILE = 0.90, 0.99
#: The rows k-means runs on (a random subset of the distinct training commands).
FIT_ROWS = 60_000
FIT_ITERATIONS = 25


def _nearest(x: torch.Tensor, centers: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(distance, index) of the nearest centre of each row of ``x [N, n]``. The centre is
    found by matrix products (no ``torch.cdist`` in the exported graph); the distance to it is
    then taken directly, so that a row scores the same alone or in a batch (the expanded
    square cancels in float32)."""
    d2 = (x * x).sum(-1, keepdim=True) - 2.0 * x @ centers.T + (centers * centers).sum(-1)
    idx = d2.argmin(-1)
    return (x - centers[idx]).norm(dim=-1), idx


class PoseFamiliarity(nn.Module):
    """Familiarity ``[..., 1]`` in [0, 1] of actor joint-unit commands ``[..., n]`` (module
    docstring). Built empty (:meth:`empty`, all poses familiar until fitted) so that a
    checkpoint's state loads into it; :meth:`fit` sets the prototypes from training commands."""

    def __init__(self, centers: torch.Tensor, lo: float, hi: float, fitted: bool) -> None:
        super().__init__()
        self.register_buffer("centers", centers.clone().float())
        self.register_buffer("bounds", torch.tensor([lo, hi], dtype=torch.float32))
        self.register_buffer("fitted", torch.tensor(bool(fitted)))

    @classmethod
    def empty(cls, n: int, k: int) -> PoseFamiliarity:
        return cls(torch.zeros(k, n), 0.0, 1.0, fitted=False)

    @property
    def k(self) -> int:
        return int(self.centers.shape[0])

    def fit(self, commands: torch.Tensor, seed: int = 0) -> PoseFamiliarity:
        """Set the prototypes (k-means of ``commands [N, n]``, joint units) and the bounds from
        the commands' own distances; returns self."""
        x = torch.unique(commands.detach().float().cpu(), dim=0)
        gen = torch.Generator().manual_seed(seed)
        if len(x) > FIT_ROWS:
            x = x[torch.randperm(len(x), generator=gen)[:FIT_ROWS]]
        k = self.k  # fewer distinct commands than prototypes: some start (and stay) twice
        pick = (
            torch.randperm(len(x), generator=gen)[:k]
            if len(x) >= k
            else torch.randint(len(x), (k,), generator=gen)
        )
        centers = x[pick].clone()
        for _ in range(FIT_ITERATIONS):
            _, idx = _nearest(x, centers)
            sums = torch.zeros_like(centers).index_add_(0, idx, x)
            counts = torch.bincount(idx, minlength=k).float()
            seen = counts > 0  # a centre no row chose stays where it is
            centers[seen] = sums[seen] / counts[seen, None]
        dist, _ = _nearest(x, centers)
        lo, hi = (float(dist.quantile(q)) for q in (LO_QUANTILE, HI_QUANTILE))
        self.centers.copy_(centers)
        self.bounds.copy_(torch.tensor([lo, max(hi, lo + 1e-6)]))
        self.fitted.fill_(True)
        return self

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        dist, _ = _nearest(q.reshape(-1, q.shape[-1]), self.centers.to(q))
        lo, hi = self.bounds[0], self.bounds[1]
        share = ((hi - dist) / (hi - lo)).clamp(0.0, 1.0).reshape(*q.shape[:-1], 1)
        return torch.where(self.fitted, share, torch.ones_like(share))  # no branch to export
