"""An asymmetric actor-critic for SAC: the critics see more than the actor.

With ``critic_features: true`` in a training config, every observation the
world hands SB3 is the policy's own observation (``policy_obs_size``
features, exactly what the companion builds on the boat) followed by
``world.CRITIC_SIZE`` features only the simulator knows: the geodesic
distance to the target, its slopes around the boat, the true depths around
the boat and the true velocities. The Q networks read all of it; the actor
reads only the first ``actor_obs_size`` inputs (``ActorInputs``), so the
exported ONNX takes the deployable observation and nothing else.

The idea is Pinto et al.'s asymmetric actor-critic ("Asymmetric Actor
Critic for Image-Based Robot Learning", RSS 2018). Why here: a value is
easier to learn from the state than from a belief (the ``privileged`` run
learns in 0.25 M steps what ``gp`` needs 1.4 M for), and the actor learns
only through the critics' gradients. The critics keep the actor's inputs
too: Baisero & Amato ("Unbiased Asymmetric Reinforcement Learning under
Partial Observability", AAMAS 2022) show a critic of the state alone is
biased where the actor cannot know the state, and one of history and state
is not; the four frames and the belief stand in for the history here.
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.sac.policies import Actor, SACPolicy


class ActorInputs(BaseFeaturesExtractor):
    """The first ``n`` features of the observation (the policy's own)."""

    def __init__(self, observation_space: gym.spaces.Box, n: int):
        if not 0 < n <= observation_space.shape[0]:
            raise ValueError(f"actor_obs_size {n} outside 1..{observation_space.shape[0]}")
        super().__init__(observation_space, features_dim=n)
        self.n = n

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return observations[:, : self.n]


class AsymmetricSACPolicy(SACPolicy):
    """SACPolicy whose actor sees ``actor_obs_size`` inputs; the critics see all."""

    def __init__(self, *args, actor_obs_size: int, **kwargs):
        self.actor_obs_size = int(actor_obs_size)
        kwargs["share_features_extractor"] = False
        super().__init__(*args, **kwargs)

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> Actor:
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, ActorInputs(self.observation_space, self.actor_obs_size))
        return Actor(**actor_kwargs).to(self.device)

    def _get_constructor_parameters(self) -> dict:
        data = super()._get_constructor_parameters()
        data["actor_obs_size"] = self.actor_obs_size
        return data
