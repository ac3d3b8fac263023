"""What every chain kind answers, planar or spatial: the base of rsplan.planar.kinds and
rsplan.spatial.kinds.

The planning stages never ask how many joints a chain has; they ask its kind, chosen once per
model (the pattern of mink's limits: one interface, the caller never asks which kind it holds).
Every kind answers its name, whether it has joints to spare (``redundant``), and the rules by
which the singular-value margin and the joint limits enter the plan (``margin_rule``,
``limits_rule``, the report's words).
"""
from __future__ import annotations

from abc import ABC, abstractmethod

MODES = ("pinv", "min_base_rotation", "auto")  # joint-rate resolutions of a redundant planar chain (task key)


class ChainKind(ABC):
    """The questions every kind answers, planar or spatial (see the module docstring).
    Stateless: one instance each."""

    name: str = ""
    redundant: bool = False  # J_g has a null space; the report names its resolution

    @abstractmethod
    def margin_rule(self, n: int) -> str:
        """Which cells the singular-value margin removes, in words (the report's ``rule``)."""

    @abstractmethod
    def limits_rule(self, n: int) -> str:
        """Which cells the joint limits remove, in words."""
