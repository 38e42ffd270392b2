"""Semantic knowledge (paper section IV) and the high-level reasoner (section VII).

Public API: the semantic network (:class:`SemanticGraph`, :class:`RegionNode`, the value enums and the
paper's InitGraph / AddNode / AddEdge / UpdateGraph), the costs the mission hands over
(:class:`RegionCosts`), and the :class:`Reasoner` whose NextBestRgn / BestRgnHome return a
:class:`Decision`. The logic itself is in ``rules.lp``.
"""

from explorer.knowledge.costs import RegionCosts
from explorer.knowledge.reasoner import RULES_PATH, Decision, Reasoner, RuleError
from explorer.knowledge.semantic_graph import (
    REGION_TYPES,
    ROBOT_ID,
    AddEdge,
    AddNode,
    Exploration,
    Gas,
    InitGraph,
    RegionNode,
    SemanticGraph,
    UpdateGraph,
    Vision,
)
from explorer.knowledge.serialize import metres_to_cm, read_graphml, write_graphml

EXAMPLES_DIR = RULES_PATH.parent / "examples"

__all__ = [
    "AddEdge", "AddNode", "Decision", "EXAMPLES_DIR", "Exploration", "Gas", "InitGraph", "REGION_TYPES",
    "ROBOT_ID", "RULES_PATH", "Reasoner", "RegionCosts", "RegionNode", "RuleError", "SemanticGraph",
    "UpdateGraph", "Vision", "metres_to_cm", "read_graphml", "write_graphml",
]
