"""Phase-1 throughput (SPEC 10: both networks on the default data in under 2 minutes).

Figures: training frames per second of each VAE at the paper's batch size (128), batched
encode+decode rates (inference, as Phase 2 uses the frozen networks), and the time 10 epochs
over the default data sizes would take at the measured rates.
"""

from __future__ import annotations

# Default data sizes: ~40k training skeletons, 90 % of 6 x 20k robot frames.
SKELETON_FRAMES = 40_000
ROBOT_FRAMES = 108_000
EPOCHS = 10


def run(quick: bool = False) -> dict[str, float]:
    import torch

    from c3po.threads import torch_threads

    torch.manual_seed(0)
    with torch_threads(1):  # as phase 1 trains (recipe key phase1.num_threads)
        return _measure(quick)


def _measure(quick: bool) -> dict[str, float]:
    import torch

    from c3po.bench import median_rate
    from c3po.networks import robot_vae, skeleton_vae
    from c3po.phase1 import VAETrainer

    n = 2048 if quick else 8192
    repeats = 3 if quick else 5
    figures: dict[str, float] = {}
    for name, model, dim in (("skeleton", skeleton_vae(), 75), ("robot", robot_vae(14), 14)):
        trainer = VAETrainer(model, lr=1e-4, weight_decay=1e-6, batch_size=128, beta=0.0)
        x = torch.randn(n, dim)
        g = torch.Generator().manual_seed(0)

        def train_epoch(trainer=trainer, x=x, g=g) -> int:
            trainer.epoch(x, g)
            return x.shape[0]

        figures[f"{name}_train_frames_per_s"] = median_rate(train_epoch, repeats, warmup=1)
        batch = torch.randn(4096, dim)

        @torch.no_grad()
        def infer(model=model, batch=batch) -> int:
            model.reconstruct(batch)
            return batch.shape[0]

        figures[f"{name}_reconstruct_frames_per_s"] = median_rate(infer, repeats * 4, warmup=2)
    figures["phase1_default_estimate_s"] = EPOCHS * (
        SKELETON_FRAMES / figures["skeleton_train_frames_per_s"]
        + ROBOT_FRAMES / figures["robot_train_frames_per_s"]
    )
    return figures
