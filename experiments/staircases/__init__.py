"""Adaptive procedures: transformed up-down staircases, QUEST+, interleaving, estimates, and their builders.

:mod:`experiments.staircases.procedures` builds a fresh procedure from a
protocol template (the ``PROCEDURE_TYPES`` registry).

Every procedure follows :class:`experiments.staircases.base.Procedure` and
serialises its whole state with ``to_dict`` / ``from_dict``.
"""

from experiments.staircases.base import Procedure, procedure_from_dict
from experiments.staircases.interleave import Interleaved
from experiments.staircases.questplus import QuestPlus
from experiments.staircases.updown import UpDown

__all__ = ["Interleaved", "Procedure", "QuestPlus", "UpDown", "procedure_from_dict"]
