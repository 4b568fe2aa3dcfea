"""TorchRL environments and transforms: the batched phase-2 retargeting environment."""
