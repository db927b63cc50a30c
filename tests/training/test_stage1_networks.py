"""The skill actor inside rsl-rl's PPO, and its export to hb_drake policy checkpoints."""

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from hb_drake.models.robot_table import JOINT_NAMES
from hb_drake.policies.checkpoint import load_policy_checkpoint
from training.export import export_stage1, make_layout
from training.networks import SkillActorModel

N, SKILL, CTX, A, Z = 32, 7, 11, 29, 3


def _obs(seed=0):
    g = torch.Generator().manual_seed(seed)
    return TensorDict({"skill": 3.0 + 2.0 * torch.randn(N, SKILL, generator=g),
                       "context": -1.0 + 0.5 * torch.randn(N, CTX, generator=g)},
                      batch_size=[N])  # fmt: skip


def _actor(obs, normalization=True):
    torch.manual_seed(0)
    return SkillActorModel(obs, {"actor": ["skill", "context"]}, "actor", A,
                           hidden_dims=(16, 16), activation="elu",
                           obs_normalization=normalization,
                           distribution_cfg={"class_name": "GaussianDistribution",
                                             "init_std": 0.5},
                           encoder_groups=["skill"], latent_dim=Z,
                           encoder_hidden_dims=(12, 10))  # fmt: skip


def test_latent_bounded_and_policy_sees_skill_only_through_z():
    obs = _obs()
    actor = _actor(obs, normalization=False)
    z = actor.skill_latent(obs)
    assert z.shape == (N, Z) and torch.all(z.abs() <= 1.0)
    assert actor.mlp[0].in_features == Z + CTX
    assert actor.encoder[0].in_features == SKILL + CTX  # encoder gets [skill, s, a_{t-1}]
    # Changing the skill observation changes the action only through z: with the encoder's
    # output pinned, the actions do not move.
    obs2 = obs.clone()
    obs2["skill"] = obs2["skill"] + 5.0
    with torch.no_grad():
        actor.encoder[-2].weight.zero_()
        actor.encoder[-2].bias.fill_(0.3)
        np.testing.assert_allclose(actor(obs).numpy(), actor(obs2).numpy(), atol=1e-6)


def test_bad_groups_rejected():
    obs = _obs()
    with pytest.raises(ValueError, match="not in the 'actor'"):
        SkillActorModel(obs, {"actor": ["context"]}, "actor", A, encoder_groups=["skill"])
    with pytest.raises(ValueError, match="context group"):
        SkillActorModel(obs, {"actor": ["skill"]}, "actor", A, encoder_groups=["skill"])


def test_export_round_trip_matches_torch(tmp_path):
    obs = _obs()
    actor = _actor(obs)
    actor.train()
    actor.update_normalization(obs)  # non-trivial normalizer statistics
    actor.eval()
    names = ([f"skill/{i}" for i in range(SKILL)]
             + [f"joint_vel/{JOINT_NAMES[i]}" for i in range(CTX)])
    scale = np.linspace(0.1, 0.5, A)
    offset = np.linspace(-0.2, 0.2, A)
    layout = make_layout(actor_obs_names=names, activation="elu", latent_dim=Z,
                         joint_names=JOINT_NAMES, policy_rate_hz=50.0, physics_rate_hz=1000.0,
                         action_scale=scale, action_offset=offset,
                         normalizer_eps=actor.obs_normalizer.eps)  # fmt: skip
    torch.save({"actor_state_dict": actor.state_dict(), "iter": 7,
                "infos": {"layout": layout, "config": {"seed": 1}}}, tmp_path / "model_7.pt")
    paths = export_stage1(tmp_path, tmp_path / "export")
    low = load_policy_checkpoint(paths["low_level"], expected={"kind": "low_level",
                                                                "joint_names": JOINT_NAMES})
    enc = load_policy_checkpoint(paths["skill_encoder"], expected={"kind": "skill_encoder"})
    assert low.extra["iteration"] == 7
    raw_obs = torch.cat([obs["skill"], obs["context"]], dim=-1).numpy()
    with torch.no_grad():
        z_torch = actor.skill_latent(obs).numpy()
        a_torch = actor(obs).numpy()
    z_np, _ = enc.act(raw_obs)
    np.testing.assert_allclose(z_np, z_torch, atol=1e-5)
    low_in = np.concatenate([z_np, obs["context"].numpy()], axis=-1)
    raw, targets = low.act(low_in)
    np.testing.assert_allclose(raw, a_torch, atol=1e-5)
    np.testing.assert_allclose(targets, offset + scale * a_torch, atol=1e-5)
    assert low.obs_names[:Z] == ("z/0", "z/1", "z/2") and low.obs_names[Z:] == tuple(names[SKILL:])
