"""c3po: human-to-robot motion retargeting with reinforcement learning.

Implements *C-3PO: Cyclic-Three-Phase Optimization for Human-Robot Motion Retargeting based on
Reinforcement Learning* (Kim & Lee) on TorchRL and MuJoCo. See README.md for the tour.
"""

__version__ = "0.1.0"
