"""Discriminators and their losses: Stage 3's latent-style D(z, s~) and AMP's transition D.

Stage 3 (binary cross-entropy, the reference design): D_psi(z, s~) = sigmoid(f_psi(z, s~)) is
trained on positives (z, s~) from Stage 1 rollouts labelled 0.9 (a smoothed "real" label) and on
the planner's (z, s~) labelled 0, with a gradient penalty on the positives
gp * E[|grad_x f_psi(x)|^2]; the planner's style reward is r_style = -log(1 - D), clamped so it
stays finite as D -> 1.

AMP (Peng et al. 2021, "AMP: Adversarial Motion Priors for Stylized Physics-Based Character
Control", Eqs. 6-8): a least-squares discriminator on state transitions (s, s'), targets +1 for
reference transitions and -1 for the policy's, gradient penalty (w_gp / 2) E_ref[|grad D|^2];
r_style = max(0, 1 - 0.25 (D - 1)^2).

Inputs are normalized with fixed statistics (set from the positives / reference data), so the
discriminator's scale does not drift with the policy's samples.
"""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F

from rsl_rl.modules import MLP


class Discriminator(nn.Module):
    """An MLP logit f(x) on normalized inputs x = (input - mean) / std (rsl-rl's MLP)."""

    def __init__(self, input_dim: int, hidden_dims=(256, 256), activation: str = "elu"):
        super().__init__()
        self.input_dim = int(input_dim)
        self.net = MLP(input_dim=self.input_dim, output_dim=1, hidden_dims=list(hidden_dims),
                       activation=activation)  # fmt: skip
        self.register_buffer("mean", torch.zeros(self.input_dim))
        self.register_buffer("std", torch.ones(self.input_dim))

    def set_normalization(self, data: torch.Tensor, eps: float = 1e-2) -> None:
        """Fix the input statistics from ``data`` (M, input_dim)."""
        self.mean.copy_(data.mean(dim=0))
        self.std.copy_(data.std(dim=0) + eps)

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def logit(self, x: torch.Tensor) -> torch.Tensor:
        """f(x) (M,) for raw inputs x (M, input_dim)."""
        return self.net(self.normalize(x)).squeeze(-1)


def bce_discriminator_loss(logit_pos: torch.Tensor, logit_neg: torch.Tensor,
                           positive_label: float = 0.9) -> torch.Tensor:  # fmt: skip
    """BCE(sigmoid(f_pos), label) + BCE(sigmoid(f_neg), 0), each averaged over its batch."""
    pos = F.binary_cross_entropy_with_logits(logit_pos, torch.full_like(logit_pos, positive_label))
    neg = F.binary_cross_entropy_with_logits(logit_neg, torch.zeros_like(logit_neg))
    return pos + neg


def lsgan_discriminator_loss(d_ref: torch.Tensor, d_policy: torch.Tensor) -> torch.Tensor:
    """AMP's least-squares loss E_ref[(D - 1)^2] + E_pi[(D + 1)^2]."""
    return torch.mean(torch.square(d_ref - 1.0)) + torch.mean(torch.square(d_policy + 1.0))


def gradient_penalty(disc: Discriminator, x: torch.Tensor) -> torch.Tensor:
    """E[|grad_x f(x)|^2] over the batch x (raw inputs; the gradient is taken w.r.t. them)."""
    x = x.detach().clone().requires_grad_(True)
    out = disc.logit(x)
    (grad,) = torch.autograd.grad(out.sum(), x, create_graph=True)
    return torch.mean(torch.sum(torch.square(grad), dim=-1))


def style_reward_bce(logit: torch.Tensor, max_reward: float) -> torch.Tensor:
    """r_style = -log(1 - sigmoid(f)) = softplus(f), clamped to [0, max_reward]."""
    return torch.clamp(F.softplus(logit), 0.0, max_reward)


def style_reward_lsgan(d: torch.Tensor) -> torch.Tensor:
    """AMP's r_style = max(0, 1 - 0.25 (D - 1)^2)."""
    return torch.clamp(1.0 - 0.25 * torch.square(d - 1.0), min=0.0)


def accuracy(logit_pos: torch.Tensor, logit_neg: torch.Tensor,
             threshold: float = 0.0) -> tuple[float, float]:  # fmt: skip
    """(share of positives with f > threshold, share of negatives with f <= threshold)."""
    return (float((logit_pos > threshold).float().mean()),
            float((logit_neg <= threshold).float().mean()))
