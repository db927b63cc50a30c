"""The observation layouts of the training methods: which named groups, in which order, each
policy's network reads (one definition for the training env, the export and the runtime).

The groups are those of :mod:`hb_drake.policies.observation_terms`. The order is the order of
the training actor's observation groups (rsl-rl concatenates them as listed): the planner's
"planner" (``planner_obs``) then "policy" (the robot state s), and for the joint-space
baselines "last_action" after them.
"""

from __future__ import annotations

from hb_drake.policies.observation_terms import obs_names

# The robot state s of the Stage 2 task's "policy" group (the planner's and baselines' view).
PLANNER_STATE_GROUPS = ("base_lin_vel_B", "base_ang_vel_B", "projected_gravity_B",
                        "joint_pos_rel", "joint_vel")  # fmt: skip
# planner and style: [planner_obs (35), s (67)] -> z.
PLANNER_LAYOUT_GROUPS = ("planner_obs", *PLANNER_STATE_GROUPS)
# direct-ppo and amp: [planner_obs (35), s (67), last raw action (29)] -> joint targets.
JOINT_POLICY_GROUPS = ("planner_obs", *PLANNER_STATE_GROUPS, "last_action")
JOINT_METHODS = ("direct-ppo", "amp")


def planner_obs_names() -> list[str]:
    """The planner's (and Stage 3 style planner's) input names, in training's order."""
    return obs_names(PLANNER_LAYOUT_GROUPS)


def joint_policy_obs_names() -> list[str]:
    """The joint-space baselines' input names (131), in training's order."""
    return obs_names(JOINT_POLICY_GROUPS)
