"""Training: vectorized MuJoCo env, motions, augmentation, rewards, PPO stages, export."""
