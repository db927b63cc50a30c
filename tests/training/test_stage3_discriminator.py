"""The discriminator's losses, label, gradient penalty and style rewards vs hand-computed values."""

from __future__ import annotations

import math

import torch

from training.networks.discriminator import (
    Discriminator, accuracy, bce_discriminator_loss, gradient_penalty,
    lsgan_discriminator_loss, style_reward_bce, style_reward_lsgan,
)  # fmt: skip


def _sig(x):
    return 1.0 / (1.0 + math.exp(-x))


def test_bce_loss_uses_the_09_label():
    lp, ln = torch.tensor([2.0]), torch.tensor([-1.0])
    p = _sig(2.0)
    expected_pos = -(0.9 * math.log(p) + 0.1 * math.log(1 - p))
    expected_neg = -math.log(1 - _sig(-1.0))
    got = bce_discriminator_loss(lp, ln, 0.9)
    assert abs(float(got) - (expected_pos + expected_neg)) < 1e-6
    # with label 1.0 the positive term is -log(p): the label is really used
    got1 = bce_discriminator_loss(lp, ln, 1.0)
    assert abs(float(got1) - (-math.log(p) + expected_neg)) < 1e-6


def test_style_reward_is_minus_log_one_minus_d_and_clamped():
    f = torch.tensor([0.0, 1.5, 50.0, -30.0])
    r = style_reward_bce(f, max_reward=10.0)
    assert abs(float(r[0]) - math.log(2.0)) < 1e-6           # D = 0.5
    assert abs(float(r[1]) + math.log(1 - _sig(1.5))) < 1e-6  # -log(1 - D)
    assert float(r[2]) == 10.0                                # clamp, finite
    assert 0.0 <= float(r[3]) < 1e-12
    assert torch.isfinite(r).all()


def test_gradient_penalty_of_a_linear_discriminator():
    d = Discriminator(3, hidden_dims=(4,))
    # replace the net by a linear map f(x) = w . ((x - mean) / std): grad = w / std
    lin = torch.nn.Linear(3, 1)
    with torch.no_grad():
        lin.weight.copy_(torch.tensor([[1.0, 2.0, -2.0]]))
        lin.bias.zero_()
        d.std.copy_(torch.tensor([1.0, 2.0, 0.5]))
    d.net = lin
    x = torch.randn(5, 3)
    gp = gradient_penalty(d, x)
    expected = 1.0 ** 2 + (2.0 / 2.0) ** 2 + (-2.0 / 0.5) ** 2  # 18
    assert abs(float(gp.detach()) - expected) < 1e-5


def test_lsgan_loss_and_reward():
    d_ref, d_pol = torch.tensor([1.0, 0.0]), torch.tensor([-1.0, 1.0])
    # ref: (0^2 + 1^2) / 2 = 0.5; pol: (0^2 + 2^2) / 2 = 2
    assert abs(float(lsgan_discriminator_loss(d_ref, d_pol)) - 2.5) < 1e-6
    r = style_reward_lsgan(torch.tensor([1.0, -1.0, -3.0]))
    assert torch.allclose(r, torch.tensor([1.0, 0.0, 0.0]))


def test_accuracy():
    acc_p, acc_n = accuracy(torch.tensor([1.0, -1.0, 2.0, 3.0]), torch.tensor([-1.0, 0.5]))
    assert acc_p == 0.75 and acc_n == 0.5


def test_discriminator_separates_a_toy_set():
    """Trained with the BCE + 0.9 label + GP step, accuracy on each class exceeds 0.9."""
    g = torch.Generator().manual_seed(0)
    pos = torch.randn(2000, 6, generator=g) * 0.5 + torch.tensor([1.0, 0, 0, 0, 0, 0])
    neg = torch.randn(2000, 6, generator=g) * 0.5 - torch.tensor([1.0, 0, 0, 0, 0, 0])
    torch.manual_seed(0)
    torch.set_num_threads(1)
    d = Discriminator(6, hidden_dims=(32, 32))
    d.set_normalization(pos)
    opt = torch.optim.Adam(d.parameters(), lr=1e-3)
    for _ in range(300):
        i = torch.randint(0, 2000, (128,), generator=g)
        loss = bce_discriminator_loss(d.logit(pos[i]), d.logit(neg[i]), 0.9)
        loss = loss + 1.0 * gradient_penalty(d, pos[i])
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        acc_p, acc_n = accuracy(d.logit(pos), d.logit(neg))
        r_pos = style_reward_bce(d.logit(pos), 10.0).mean()
        r_neg = style_reward_bce(d.logit(neg), 10.0).mean()
    assert acc_p > 0.9 and acc_n > 0.9
    assert r_pos > r_neg + 0.5  # samples that look like positives earn more style reward
