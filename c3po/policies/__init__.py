"""Trained and shipped policies: the networks (:mod:`~c3po.policies.networks`), checkpoints
(:mod:`~c3po.policies.checkpoint`) and the shipped policies (:mod:`~c3po.policies.pretrained`).
Training writes checkpoints; evaluation and deployment read them through this package, which
imports neither a phase runner nor :mod:`c3po.evaluate`."""
