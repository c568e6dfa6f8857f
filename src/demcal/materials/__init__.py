"""Layer 2: intrinsic material properties and per-pair interaction properties."""

from demcal.materials.params import MIXING_RULES, Interaction, Material, mix_interactions

__all__ = ["Material", "Interaction", "MIXING_RULES", "mix_interactions"]
