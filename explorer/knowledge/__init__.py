"""Semantic knowledge (paper section IV) and the high-level reasoner (section VII).

Public API: the semantic network (:class:`SemanticGraph`, :class:`RegionNode`, the value enums and the
paper's InitGraph / AddNode / AddEdge / UpdateGraph), the costs the mission hands over
(:class:`RegionCosts`), and the :class:`Reasoner` whose NextBestRgn / BestRgnHome return a
:class:`Decision`. The logic itself is in ``rules.lp``.
"""

from explorer.knowledge.costs import RegionCosts
from explorer.knowledge.decision import Decision, Rejection, RejectReason
from explorer.knowledge.facts import costs_to_facts
from explorer.knowledge.reasoner import RULES_PATH, Reasoner, RuleError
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
from explorer.knowledge.serialize import (
    graph_from_json,
    graph_to_facts,
    graph_to_json,
    metres_to_cm,
    read_graphml,
    write_graphml,
)
from explorer.knowledge.tour import TourCosts, TourParams, TourPlanner

EXAMPLES_DIR = RULES_PATH.parent / "examples"

__all__ = [
    "AddEdge", "AddNode", "Decision", "EXAMPLES_DIR", "Exploration", "Gas", "InitGraph", "REGION_TYPES",
    "ROBOT_ID", "RULES_PATH", "Reasoner", "RegionCosts", "RegionNode", "RejectReason", "Rejection", "RuleError",
    "SemanticGraph", "UpdateGraph", "Vision", "costs_to_facts", "graph_from_json", "graph_to_facts",
    "TourCosts", "TourParams", "TourPlanner", "graph_to_json", "metres_to_cm", "read_graphml", "write_graphml",
]
