"""PPO extensions on rsl-rl-lib's algorithm class: a discriminator trained next to the policy
whose output becomes a style reward (Stage 3's latent style, AMP)."""
