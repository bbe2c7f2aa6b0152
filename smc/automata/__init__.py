"""Automata: LTL on finite traces to minimal DFAs with symbolic edges, and their exports."""

from __future__ import annotations

from smc.automata.dfa import DFA, Edge
from smc.automata.hoa import to_hoa
from smc.automata.minimize import minimize
from smc.automata.translate import DEFAULT_MAX_STATES, check_task, translate

__all__ = ["DFA", "Edge", "DEFAULT_MAX_STATES", "check_task", "minimize", "to_hoa", "translate"]
