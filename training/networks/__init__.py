"""Stage 1 networks: the skill-conditioned actor (skill encoder + low-level policy)."""

from training.networks.skill_actor import SkillActorModel

__all__ = ["SkillActorModel"]
