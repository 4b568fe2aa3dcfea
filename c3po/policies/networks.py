"""Phase-1 networks: the skeleton VAE (rho_s, psi_s) and the robot-motion VAE (rho_r, psi_r).

Both are plain MLP variational auto-encoders with a 7-d latent (paper Sec. IV-B):

- skeleton: 75 -> 512 -> 256 -> 128 -> 64 (ReLU) -> mu, logvar (7); decoder 7 -> 64 -> 128 -> 256
  -> 512 (ReLU) -> 75 linear;
- robot motion: n -> 256 -> 128 -> 64 (Tanh) -> mu, logvar (7); decoder 7 -> 64 -> 128 -> 256
  (Tanh) -> n linear.

Inputs and outputs are in physical units (metres for the skeleton, radians for joints). An
optional per-feature standardisation (``x_mean``/``x_std`` buffers, identity by default, which
is what the authors did) is applied inside :meth:`VAE.encode` and undone in :meth:`VAE.decode`,
so every caller sees physical units and the statistics travel with the state dict.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import torch
from torch import nn

LATENT_DIM = 7
SKELETON_DIM = 75
SKELETON_HIDDEN = (512, 256, 128, 64)
ROBOT_HIDDEN = (256, 128, 64)
_LOGVAR_RANGE = (-30.0, 20.0)  # keeps exp(logvar) finite when beta = 0 lets it drift
_ACTIVATIONS = {"relu": nn.ReLU, "tanh": nn.Tanh}


@dataclass(frozen=True)
class VAESpec:
    """Architecture of a :class:`VAE`; stored in checkpoints so a network can be rebuilt."""

    in_dim: int
    hidden: tuple[int, ...]
    activation: str
    latent_dim: int = LATENT_DIM

    def to_dict(self) -> dict:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> VAESpec:
        return cls(
            in_dim=int(d["in_dim"]),
            hidden=tuple(int(h) for h in d["hidden"]),
            activation=str(d["activation"]),
            latent_dim=int(d.get("latent_dim", LATENT_DIM)),
        )


def _mlp(sizes: Sequence[int], activation: type[nn.Module]) -> nn.Sequential:
    """Linear layers between consecutive ``sizes``, each followed by ``activation``."""
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [nn.Linear(a, b), activation()]
    return nn.Sequential(*layers)


class VAE(nn.Module):
    """MLP variational auto-encoder on flat feature vectors ``[..., in_dim]``.

    ``encode`` gives (mu, logvar); ``latent`` gives the code used at run time (the mean by
    default, a reparameterised sample on request); ``decode`` maps codes back to features.
    """

    def __init__(self, spec: VAESpec) -> None:
        super().__init__()
        if spec.activation not in _ACTIVATIONS:
            raise ValueError(f"activation must be one of {sorted(_ACTIVATIONS)}")
        act = _ACTIVATIONS[spec.activation]
        self.spec = spec
        self.encoder = _mlp((spec.in_dim, *spec.hidden), act)
        self.mu = nn.Linear(spec.hidden[-1], spec.latent_dim)
        self.logvar = nn.Linear(spec.hidden[-1], spec.latent_dim)
        self.decoder = nn.Sequential(
            _mlp((spec.latent_dim, *reversed(spec.hidden)), act),
            nn.Linear(spec.hidden[0], spec.in_dim),
        )
        self.register_buffer("x_mean", torch.zeros(spec.in_dim))
        self.register_buffer("x_std", torch.ones(spec.in_dim))

    @property
    def latent_dim(self) -> int:
        return self.spec.latent_dim

    @torch.no_grad()
    def set_normalization(self, x: torch.Tensor | None, eps: float = 1e-3) -> None:
        """Standardise features with the mean/std of ``x`` ``[N, in_dim]``; ``None`` resets."""
        if x is None:
            self.x_mean.zero_()
            self.x_std.fill_(1.0)
            return
        x = x.reshape(-1, self.spec.in_dim).to(self.x_mean)
        self.x_mean.copy_(x.mean(0))
        self.x_std.copy_(x.std(0).clamp_min(eps))

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.x_mean) / self.x_std

    def encode(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Features ``[..., in_dim]`` -> (mu, logvar), each ``[..., latent_dim]``."""
        h = self.encoder(self.normalize(x))
        return self.mu(h), self.logvar(h).clamp(*_LOGVAR_RANGE)

    def decode_normalized(self, z: torch.Tensor) -> torch.Tensor:
        """Latent -> standardised features (the space the loss is computed in)."""
        return self.decoder(z)

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        """Latent ``[..., latent_dim]`` -> features ``[..., in_dim]`` in physical units."""
        return self.decoder(z) * self.x_std + self.x_mean

    def latent(self, x: torch.Tensor, sample: bool = False) -> torch.Tensor:
        """The run-time code of ``x``: the encoder mean, or a sample when ``sample``."""
        mu, logvar = self.encode(x)
        return reparameterize(mu, logvar) if sample else mu

    def reconstruct(self, x: torch.Tensor, sample: bool = False) -> torch.Tensor:
        """``decode(latent(x))``: the filtered version of ``x`` (psi(rho(x)))."""
        return self.decode(self.latent(x, sample=sample))

    def forward(self, x: torch.Tensor, sample: bool = True) -> tuple[torch.Tensor, ...]:
        """Training pass: (reconstruction in standardised units, mu, logvar)."""
        mu, logvar = self.encode(x)
        z = reparameterize(mu, logvar) if sample else mu
        return self.decode_normalized(z), mu, logvar


def reparameterize(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """z = mu + sigma * eps with eps ~ N(0, I)."""
    return mu + torch.randn_like(mu) * torch.exp(0.5 * logvar)


def vae_loss(
    model: VAE, x: torch.Tensor, beta: float = 0.0, sample: bool = True
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(loss, mse, kl) for a batch ``x`` ``[B, in_dim]``: loss = MSE + beta * KL.

    MSE is the mean squared error per feature in the network's (possibly standardised) space;
    KL is the mean over the batch of KL(q(z|x) || N(0, I)) summed over latent dimensions.
    ``beta = 0`` is the authors' stochastic auto-encoder.
    """
    recon, mu, logvar = model(x, sample=sample)
    mse = torch.mean((recon - model.normalize(x)) ** 2)
    kl = torch.mean(-0.5 * torch.sum(1.0 + logvar - mu.pow(2) - logvar.exp(), dim=-1))
    loss = mse + beta * kl if beta else mse
    return loss, mse.detach(), kl.detach()


def skeleton_vae(latent_dim: int = LATENT_DIM) -> VAE:
    """The skeleton network rho_s / psi_s of paper Sec. IV-B (75 aligned joint coordinates)."""
    return VAE(VAESpec(SKELETON_DIM, SKELETON_HIDDEN, "relu", latent_dim))


def robot_vae(num_joints: int = 14, latent_dim: int = LATENT_DIM) -> VAE:
    """The robot-motion network rho_r / psi_r of paper Sec. IV-B (``num_joints`` joint angles)."""
    return VAE(VAESpec(num_joints, ROBOT_HIDDEN, "tanh", latent_dim))


def vae_from_state(spec: dict, state_dict: dict) -> VAE:
    """Rebuild a :class:`VAE` from a checkpoint's spec dict and state dict."""
    model = VAE(VAESpec.from_dict(spec))
    model.load_state_dict(state_dict)
    return model
