import pytest
import torch
from torch import nn

from c3po.policies.networks import (
    LATENT_DIM,
    VAE,
    VAESpec,
    robot_vae,
    skeleton_vae,
    vae_from_state,
    vae_loss,
)


def _linear_sizes(module: nn.Module) -> list[tuple[int, int]]:
    return [(m.in_features, m.out_features) for m in module.modules() if isinstance(m, nn.Linear)]


def _activations(module: nn.Module) -> set[type]:
    return {type(m) for m in module.modules() if isinstance(m, nn.ReLU | nn.Tanh)}


def test_skeleton_vae_layers_match_spec():
    vae = skeleton_vae()
    assert _linear_sizes(vae.encoder) == [(75, 512), (512, 256), (256, 128), (128, 64)]
    assert _linear_sizes(vae.mu) == [(64, 7)] and _linear_sizes(vae.logvar) == [(64, 7)]
    assert _linear_sizes(vae.decoder) == [(7, 64), (64, 128), (128, 256), (256, 512), (512, 75)]
    assert _activations(vae) == {nn.ReLU}
    assert isinstance(vae.decoder[-1], nn.Linear)  # linear output


def test_robot_vae_layers_match_spec():
    vae = robot_vae(14)
    assert _linear_sizes(vae.encoder) == [(14, 256), (256, 128), (128, 64)]
    assert _linear_sizes(vae.mu) == [(64, 7)]
    assert _linear_sizes(vae.decoder) == [(7, 64), (64, 128), (128, 256), (256, 14)]
    assert _activations(vae) == {nn.Tanh}
    assert isinstance(vae.decoder[-1], nn.Linear)


def test_shapes_batched():
    vae = skeleton_vae()
    x = torch.randn(2, 3, 75)
    mu, logvar = vae.encode(x)
    assert mu.shape == logvar.shape == (2, 3, LATENT_DIM)
    assert vae.decode(mu).shape == (2, 3, 75)
    assert vae.reconstruct(x).shape == x.shape
    assert robot_vae(9).latent(torch.randn(5, 9)).shape == (5, 7)


def test_mean_latent_is_deterministic_and_sample_is_not():
    vae = robot_vae(14)
    x = torch.randn(8, 14)
    assert torch.equal(vae.latent(x), vae.latent(x))
    mu, _ = vae.encode(x)
    assert torch.equal(vae.latent(x), mu)
    assert not torch.allclose(vae.latent(x, sample=True), mu)


def test_loss_beta_zero_is_mse_and_kl_adds():
    torch.manual_seed(0)
    vae = robot_vae(14)
    x = torch.randn(32, 14)
    torch.manual_seed(1)
    loss0, mse0, kl0 = vae_loss(vae, x, beta=0.0)
    assert torch.isclose(loss0, mse0)
    torch.manual_seed(1)
    loss1, mse1, kl1 = vae_loss(vae, x, beta=0.5)
    assert torch.isclose(mse0, mse1) and kl1 > 0
    assert torch.isclose(loss1, mse1 + 0.5 * kl1)


@pytest.fixture
def one_thread():
    """Small networks train fastest, and most predictably on a shared CPU, on one thread."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_tiny_training_lowers_loss(one_thread):
    torch.manual_seed(0)
    basis = torch.randn(3, 14)
    x = torch.randn(512, 3) @ basis * 0.3  # 3-d structure the 7-d latent can capture
    vae = robot_vae(14)
    opt = torch.optim.Adam(vae.parameters(), lr=1e-3)
    first = vae_loss(vae, x, sample=False)[1].item()
    for _ in range(200):
        loss, _, _ = vae_loss(vae, x[torch.randint(0, 512, (64,))])
        opt.zero_grad()
        loss.backward()
        opt.step()
    last = vae_loss(vae, x, sample=False)[1].item()
    assert last < 0.3 * first


def test_normalization_travels_with_state_dict():
    torch.manual_seed(0)
    x = torch.randn(100, 14) * 3.0 + 2.0
    vae = robot_vae(14)
    vae.set_normalization(x)
    assert torch.allclose(vae.normalize(x).mean(0), torch.zeros(14), atol=1e-5)
    twin = vae_from_state(vae.spec.to_dict(), vae.state_dict())
    assert torch.allclose(twin.reconstruct(x), vae.reconstruct(x))
    vae.set_normalization(None)
    assert torch.equal(vae.x_std, torch.ones(14))


def test_bad_activation_rejected():
    with pytest.raises(ValueError):
        VAE(VAESpec(4, (8,), "gelu"))


def test_logvar_is_bounded():
    vae = robot_vae(14)
    with torch.no_grad():
        vae.logvar.bias.fill_(-1e4)
    _, logvar = vae.encode(torch.zeros(1, 14))
    assert torch.isfinite(logvar.exp()).all() and logvar.min() >= -30
