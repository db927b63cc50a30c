"""Training: vectorized MuJoCo env, motions, augmentation, rewards, PPO stages, export."""

# The rsl-rl-lib release the training code is written against (its runner/algorithm keys, model
# constructors and logger buffers). The lock file pins it; tests/test_locked_environment.py
# checks the installed release is this one.
RSL_RL_VERSION = "6.1.0"
