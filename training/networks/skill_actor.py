"""The Stage 1 actor: skill encoder -> z in [-1, 1]^d -> low-level policy, as one rsl-rl model.

    x = normalize([skill obs, context obs])           (rsl-rl EmpiricalNormalization)
    z = tanh(encoder(x))                              (3 linear layers, d = latent_dim)
    mean = low_level([z, context part of x])          (rsl-rl MLP; PPO's Gaussian on top)

"context" is the robot context [s, a_{t-1}] (the observation groups the deployed low-level
policy also sees); "skill" groups (upcoming reference frames, hit target, time-to-hit) reach
the network only through z. This bottleneck is what makes the low-level policy reusable: in
Stage 2 a planner outputs z and the Drake ``LowLevelPolicy`` consumes z + robot state + last
action.

Why a custom piece: rsl-rl-lib's ``MLPModel`` maps the concatenated observation groups
through one MLP; it has no way to route some groups only through a bounded latent. The subclass
below changes just that (``get_latent``/``_get_latent_dim``, the hooks ``MLPModel`` exposes)
and keeps everything else of rsl-rl: normalization, the Gaussian distribution, PPO, storage,
save/load. ``self.mlp`` *is* the low-level policy and ``self.encoder`` the skill encoder, both
``rsl_rl.modules.MLP``s, which is the layout :mod:`hb_drake.policies.checkpoint` stores.
"""

from __future__ import annotations

import torch
import torch.nn as nn
from tensordict import TensorDict

from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP, HiddenState


class SkillActorModel(MLPModel):
    """Skill encoder + low-level policy as one rsl-rl actor model.

    Args (besides ``MLPModel``'s; ``hidden_dims`` are the low-level policy's):
        encoder_groups: observation groups of the actor set that only the encoder sees.
        latent_dim: dimension of z (the config's ``networks.latent_dim``; required).
        encoder_hidden_dims: hidden layers of the encoder (2 hidden = a 3-layer MLP).
    """

    def __init__(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str,
                 output_dim: int, hidden_dims=(256, 256, 128), activation: str = "elu",
                 obs_normalization: bool = False, distribution_cfg: dict | None = None,
                 encoder_groups: tuple[str, ...] | list[str] = ("skill",), latent_dim: int | None = None,
                 encoder_hidden_dims=(256, 128)) -> None:  # fmt: skip
        groups = list(obs_groups[obs_set])
        missing = [g for g in encoder_groups if g not in groups]
        if missing:
            raise ValueError(f"encoder_groups {missing} are not in the '{obs_set}' observation "
                             f"set {groups}")  # fmt: skip
        if len(encoder_groups) == len(groups):
            raise ValueError("the low-level policy needs at least one context group besides "
                             f"the encoder groups {list(encoder_groups)}")  # fmt: skip
        if latent_dim is None:
            raise ValueError("SkillActorModel needs latent_dim (Stage 1's networks.latent_dim)")
        # Plain attributes read by _get_latent_dim() during MLPModel.__init__.
        self._latent_dim_z = int(latent_dim)
        sizes = [int(obs[g].shape[-1]) for g in groups]
        ctx, off = [], 0
        for g, n in zip(groups, sizes):
            if g not in encoder_groups:
                ctx.extend(range(off, off + n))
            off += n
        self._context_dim = len(ctx)
        super().__init__(obs=obs, obs_groups=obs_groups, obs_set=obs_set, output_dim=output_dim,
                         hidden_dims=hidden_dims, activation=activation,
                         obs_normalization=obs_normalization,
                         distribution_cfg=distribution_cfg)  # fmt: skip
        self.encoder_groups = tuple(encoder_groups)
        self.context_groups = tuple(g for g in groups if g not in encoder_groups)
        self.register_buffer("context_index", torch.tensor(ctx, dtype=torch.long))
        self.encoder = MLP(input_dim=self.obs_dim, output_dim=self._latent_dim_z,
                           hidden_dims=list(encoder_hidden_dims), activation=activation,
                           last_activation="tanh")  # fmt: skip
        self.encoder_hidden_dims = tuple(int(h) for h in encoder_hidden_dims)
        self.hidden_dims = tuple(int(h) for h in hidden_dims)
        self.activation = activation

    @property
    def latent_dim(self) -> int:
        return self._latent_dim_z

    @property
    def context_dim(self) -> int:
        return self._context_dim

    def _get_latent_dim(self) -> int:
        return self._latent_dim_z + self._context_dim

    def normalized_input(self, obs: TensorDict) -> torch.Tensor:
        """The normalized actor input [skill, context] (the encoder's input)."""
        x = torch.cat([obs[g] for g in self.obs_groups], dim=-1)
        return self.obs_normalizer(x)

    def skill_latent(self, obs: TensorDict) -> torch.Tensor:
        """z = tanh(encoder(x)) in [-1, 1]^latent_dim."""
        return self.encoder(self.normalized_input(obs))

    def get_latent(self, obs: TensorDict, masks: torch.Tensor | None = None,
                   hidden_state: HiddenState = None) -> torch.Tensor:  # fmt: skip
        x = self.normalized_input(obs)
        z = self.encoder(x)
        return torch.cat([z, x.index_select(-1, self.context_index)], dim=-1)

    def as_jit(self) -> nn.Module:
        raise NotImplementedError("export with training.export (hb_drake policy checkpoints)")

    def as_onnx(self, verbose: bool) -> nn.Module:
        raise NotImplementedError("export with training.export (hb_drake policy checkpoints)")
