"""HOA v1 export of a DFA, in the encoding Spot uses for automata on finite words.

HOA has no finite-word acceptance of its own. Spot's LTLf tooling
(``spot.to_finite``, ``spot.from_finite``, ``ltlfilt --from-ltlf``) represents
a DFA as an automaton with state-based ``Buchi`` acceptance in which the
marked states are the *final* states, read as finite-word acceptance. smc
writes exactly that: ``acc-name: Buchi``, ``Acceptance: 1 Inf(0)``,
``properties: state-acc``, accepting states carrying ``{0}``; so
``spot.automaton(text)`` gives back what ``spot.to_finite`` would have
produced (our automaton is also complete, and says so).
"""

from __future__ import annotations

from smc.automata.bdd import Spelling
from smc.automata.dfa import DFA, collector_paused
from smc.logic.boolexpr import BoolExpr
from smc.logic.formula import to_string as formula_text

__all__ = ["to_hoa"]


def _quoted(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _label(e: BoolExpr, index: dict[str, int], texts: dict[BoolExpr, str] | None = None) -> str:
    """HOA's text of a label; ``texts``, if given, keeps each node's, unbracketed, for the file's other labels (as in ``to_string``)."""
    known: dict[BoolExpr, str] = {} if texts is None else texts

    def show(node: BoolExpr, parent: str | None) -> str:
        op = node.op
        text = known.get(node)
        if text is None:
            if op == "true":
                text = "t"
            elif op == "false":
                text = "f"
            elif op == "var":
                text = str(index[node.name])  # type: ignore[index]
            elif op == "!":
                text = "!" + show(node.args[0], "!")
            else:
                text = op.join([show(a, op) for a in node.args])
            known[node] = text
        return f"({text})" if (op == "&" or op == "|") and parent is not None and parent != op else text

    return show(e, None)


@collector_paused
def to_hoa(dfa: DFA) -> str:
    """The HOA v1 text of ``dfa`` (finite-word acceptance, Spot's encoding)."""
    index = {name: i for i, name in enumerate(dfa.propositions)}
    lines = ["HOA: v1"]
    if dfa.formula is not None:
        lines.append(f"name: {_quoted(formula_text(dfa.formula))}")
    lines += [
        f"States: {dfa.states}",
        f"Start: {dfa.initial}",
        " ".join([f"AP: {len(dfa.propositions)}", *(_quoted(p) for p in dfa.propositions)]),
        "acc-name: Buchi",
        "Acceptance: 1 Inf(0)",
        "properties: trans-labels explicit-labels state-acc deterministic complete",
        "--BODY--",
    ]
    texts: dict[BoolExpr, str] = {}
    spelling = Spelling(lambda label: _label(label, index, texts), "&")
    for state in range(dfa.states):
        lines.append(f"State: {state}" + (" {0}" if state in dfa.accepting else ""))
        lines.extend(f"[{text}] {target}" for target, text in dfa.label_texts(state, spelling))
    lines.append("--END--")
    return "\n".join(lines) + "\n"
