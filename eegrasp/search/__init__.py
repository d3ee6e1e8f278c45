"""Pose search: candidate palm placements, the batched screen, the planner on survivors, robust ranking.

`search(hand, columns, superquadric, wrench, SearchSettings(...))` is the library entry point
(`eegrasp search` calls it); see docs/search.md.
"""

from eegrasp.search.run import Grasp, SearchResult, SearchSettings, search

__all__ = ["Grasp", "SearchResult", "SearchSettings", "search"]
