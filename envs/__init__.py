"""TorchRL environments and transforms: the batched phase-2 retargeting environment.

- :class:`RetargetEnv` (``retarget``): N skeleton streams and N simulated robots, batched;
- the transforms (``transforms``): skeleton encoding, filtered reward, cyclic state, latent
  action decoding, reward scaling;
- :func:`make_env` / :func:`make_inference` (``factory``): the one assembly of the chain for
  training, evaluation and deployment;
- :func:`make_dmc_env` / :class:`RetargetTask` (``dmc``): the same task as a dm_control
  environment (imported on first use).
"""

from c3po.envs.factory import (
    ACTOR_KEY,
    CRITIC_KEYS,
    CRITICS,
    REWARD_SKELETONS,
    RetargetPolicy,
    critic_key,
    make_env,
    make_eval_env,
    make_inference,
    obs_norm_state,
    policy_keys,
    set_frozen,
)
from c3po.envs.kinematics import MujocoKeypoints
from c3po.envs.retarget import RetargetEnv, arm_reward
from c3po.envs.stream import SkeletonStream
from c3po.envs.transforms import (
    CommandSmoothing,
    CyclicState,
    DiscountedReturnScaling,
    LatentActionDecoding,
    SkeletonEncoding,
    SkeletonReward,
)

_DMC = ("RetargetTask", "ServoPhysics", "make_dmc_env", "servo_physics")

__all__ = [
    "ACTOR_KEY", "CRITICS", "CRITIC_KEYS", "REWARD_SKELETONS", "CommandSmoothing",
    "CyclicState", "DiscountedReturnScaling", "LatentActionDecoding", "MujocoKeypoints",
    "RetargetEnv", "RetargetPolicy", "SkeletonEncoding", "SkeletonReward", "SkeletonStream",
    "arm_reward", "critic_key", "make_env", "make_eval_env", "make_inference",
    "obs_norm_state", "policy_keys", "set_frozen", *_DMC,
]  # fmt: skip


def __getattr__(name: str):  # the dm_control side loads dm_control only when asked for
    if name in _DMC:
        from c3po.envs import dmc

        return getattr(dmc, name)
    raise AttributeError(f"module 'c3po.envs' has no attribute {name!r}")
