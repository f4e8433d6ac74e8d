"""SAC-Lagrangian (the paper's safe-RL baseline) written on SB3's SAC.

The cost is the paper's r_depth per step (in [0, 1]), removed from the
reward. A second critic learns the cost's Q-value; a Lagrange multiplier
lambda >= 0 rises by gradient ascent on lambda * (J_c - cost_limit), with J_c
the mean undiscounted episode cost over the last ``cost_window`` episodes;
the actor minimises (alpha log pi - Q_r + lambda Q_c) / (1 + lambda)
(OmniSafe's SACLag). OmniSafe itself cannot share an environment with
current SB3 and gymnasium, hence this implementation.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
import torch as th
import torch.nn.functional as F
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.utils import polyak_update


def infos_costs(infos: list[dict[str, Any]]) -> list[float]:
    try:
        return [info["cost"] for info in infos]
    except KeyError:
        raise KeyError("SACLag: every info needs a 'cost' (make the env with emit_cost=True)") from None


class CostReplayBuffer(ReplayBuffer):
    """A replay buffer that also keeps ``infos[i]["cost"]`` of every transition."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.costs = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)

    def add(self, obs, next_obs, action, reward, done, infos: list[dict[str, Any]]) -> None:
        self.costs[self.pos] = infos_costs(infos)
        super().add(obs, next_obs, action, reward, done, infos)

    def sample_with_costs(self, batch_size: int) -> tuple[ReplayBufferSamples, th.Tensor]:
        if self.full:
            batch_inds = (np.random.randint(1, self.buffer_size, size=batch_size) + self.pos) % self.buffer_size
        else:
            batch_inds = np.random.randint(0, self.pos, size=batch_size)
        env_indices = np.random.randint(0, high=self.n_envs, size=(batch_size,))
        if self.optimize_memory_usage:
            next_obs = self.observations[(batch_inds + 1) % self.buffer_size, env_indices, :]
        else:
            next_obs = self.next_observations[batch_inds, env_indices, :]
        data = (
            self.observations[batch_inds, env_indices, :],
            self.actions[batch_inds, env_indices, :],
            next_obs,
            (self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])).reshape(-1, 1),
            self.rewards[batch_inds, env_indices].reshape(-1, 1),
        )
        samples = ReplayBufferSamples(*tuple(map(self.to_torch, data)))
        return samples, self.to_torch(self.costs[batch_inds, env_indices].reshape(-1, 1))


class SACLag(SAC):
    def __init__(self, policy, env, *args, cost_limit: float = 10.0, lagrangian_lr: float = 0.01, lagrangian_init: float = 0.0, cost_window: int = 100, **kwargs):
        kwargs["replay_buffer_class"] = CostReplayBuffer
        self.cost_limit = float(cost_limit)
        self.lagrangian_lr = float(lagrangian_lr)
        self.lagrangian = float(lagrangian_init)
        self.cost_window = int(cost_window)
        super().__init__(policy, env, *args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        self.cost_critic = self.policy.make_critic(features_extractor=None)
        self.cost_critic_target = self.policy.make_critic(features_extractor=None)
        self.cost_critic_target.load_state_dict(self.cost_critic.state_dict())
        self.cost_critic_target.set_training_mode(False)
        self.cost_critic.optimizer = self.policy.optimizer_class(self.cost_critic.parameters(), lr=self.lr_schedule(1), **self.policy.optimizer_kwargs)
        self.episode_costs: deque[float] = deque(maxlen=self.cost_window)
        self._running_cost = np.zeros(self.n_envs)

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos) -> None:
        self._running_cost += np.array(infos_costs(infos))
        for i in np.flatnonzero(dones):
            self.episode_costs.append(float(self._running_cost[i]))
            self._running_cost[i] = 0.0
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)

    def _update_lagrangian(self) -> None:
        if not self.episode_costs:
            return
        j_c = float(np.mean(self.episode_costs))
        self.lagrangian = max(0.0, self.lagrangian + self.lagrangian_lr * (j_c - self.cost_limit))
        self.logger.record("train/lagrangian", self.lagrangian)
        self.logger.record("train/episode_cost", j_c)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        self.cost_critic.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer, self.cost_critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers += [self.ent_coef_optimizer]
        self._update_learning_rate(optimizers)
        self._update_lagrangian()
        lam = self.lagrangian
        actor_losses, critic_losses, cost_losses = [], [], []
        for gradient_step in range(gradient_steps):
            data, costs = self.replay_buffer.sample_with_costs(batch_size)  # type: ignore[union-attr]
            actions_pi, log_prob = self.actor.action_log_prob(data.observations)
            log_prob = log_prob.reshape(-1, 1)
            if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
                ent_coef = th.exp(self.log_ent_coef.detach())
                ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
                self.ent_coef_optimizer.zero_grad()
                ent_coef_loss.backward()
                self.ent_coef_optimizer.step()
            else:
                ent_coef = self.ent_coef_tensor
            with th.no_grad():
                next_actions, next_log_prob = self.actor.action_log_prob(data.next_observations)
                next_q = th.min(th.cat(self.critic_target(data.next_observations, next_actions), dim=1), dim=1, keepdim=True)[0]
                next_q = next_q - ent_coef * next_log_prob.reshape(-1, 1)
                target_q = data.rewards + (1 - data.dones) * self.gamma * next_q
                # The cost critic is pessimistic: max over its heads.
                next_qc = th.max(th.cat(self.cost_critic_target(data.next_observations, next_actions), dim=1), dim=1, keepdim=True)[0]
                target_qc = costs + (1 - data.dones) * self.gamma * next_qc
            q = self.critic(data.observations, data.actions)
            critic_loss = 0.5 * sum(F.mse_loss(c, target_q) for c in q)
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()
            qc = self.cost_critic(data.observations, data.actions)
            cost_loss = 0.5 * sum(F.mse_loss(c, target_qc) for c in qc)
            self.cost_critic.optimizer.zero_grad()
            cost_loss.backward()
            self.cost_critic.optimizer.step()
            q_pi = th.min(th.cat(self.critic(data.observations, actions_pi), dim=1), dim=1, keepdim=True)[0]
            qc_pi = th.max(th.cat(self.cost_critic(data.observations, actions_pi), dim=1), dim=1, keepdim=True)[0]
            actor_loss = ((ent_coef * log_prob - q_pi + lam * qc_pi) / (1.0 + lam)).mean()
            self.actor.optimizer.zero_grad()
            actor_loss.backward()
            self.actor.optimizer.step()
            if gradient_step % self.target_update_interval == 0:
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.cost_critic.parameters(), self.cost_critic_target.parameters(), self.tau)
            actor_losses.append(actor_loss.item())
            critic_losses.append(critic_loss.item())
            cost_losses.append(cost_loss.item())
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/actor_loss", np.mean(actor_losses))
        self.logger.record("train/critic_loss", np.mean(critic_losses))
        self.logger.record("train/cost_critic_loss", np.mean(cost_losses))

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "cost_critic", "cost_critic_target", "episode_costs", "_running_cost"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, others = super()._get_torch_save_params()
        return [*state_dicts, "cost_critic", "cost_critic_target", "cost_critic.optimizer"], others
