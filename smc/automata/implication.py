"""Syntactic implication between LTLf formulas in negation normal form.

:meth:`Implications.implies` answers "does ``f`` imply ``g`` at every position
of every finite trace?" by structural rules in the style of Somenzi and
Bloem's (also used by Spot's simplifier), restated for finite traces. It is
sound and deliberately incomplete: ``True`` is a proof, ``False`` only means
no rule applied. The translator uses it to merge progression states that
differ only on assignments of obligations no trace can produce.

Finite traces change some rules: there is a last position, where ``X g`` is
false and ``WX g`` true, so ``G X a`` (and any ``G g`` where ``g`` needs a next
position) is unsatisfiable, while ``G a`` does not imply ``X G a``.
"""

from __future__ import annotations

from smc.logic.formula import Formula

__all__ = ["Implications"]


class Implications:
    """Memoised implication, unsatisfiability and "needs a next position" checks."""

    def __init__(self) -> None:
        self._implies: dict[tuple[Formula, Formula], bool] = {}
        self._unsatisfiable: dict[Formula, bool] = {}
        self._needs_next: dict[Formula, bool] = {}

    def needs_next(self, f: Formula) -> bool:
        """Whether ``f`` can only hold at a position that is not the last (``f`` implies ``X true``)."""
        done = self._needs_next.get(f)
        if done is not None:
            return done
        op, args = f.op, f.args
        if op == "X":
            result = True
        elif op == "false":
            result = True
        elif op == "&":
            result = any(self.needs_next(a) for a in args)
        elif op == "|":
            result = all(self.needs_next(a) for a in args)
        elif op in ("F", "G"):  # F g: g somewhere from here; G g: g here
            result = self.needs_next(args[0])
        elif op in ("U", "R"):  # a U b implies F b; a R b implies b
            result = self.needs_next(args[1])
        elif op == "M":  # a M b implies F (a & b)
            result = self.needs_next(args[0]) or self.needs_next(args[1])
        elif op == "W":  # a W b implies a | b
            result = self.needs_next(args[0]) and self.needs_next(args[1])
        else:  # constants true, literals, WX
            result = False
        self._needs_next[f] = result
        return result

    def unsatisfiable(self, f: Formula) -> bool:
        """Whether no position of any finite trace satisfies ``f`` (proved syntactically)."""
        done = self._unsatisfiable.get(f)
        if done is not None:
            return done
        op, args = f.op, f.args
        if op == "false":
            result = True
        elif op == "&":
            result = any(self.unsatisfiable(a) for a in args)  # simplify already removed p & !p
        elif op == "|":
            result = all(self.unsatisfiable(a) for a in args)
        elif op in ("X", "F"):
            result = self.unsatisfiable(args[0])
        elif op == "G":  # G g needs g at the last position
            result = self.unsatisfiable(args[0]) or self.needs_next(args[0])
        elif op == "U":
            result = self.unsatisfiable(args[1])
        elif op == "M":
            result = self.unsatisfiable(args[0]) or self.unsatisfiable(args[1])
        elif op == "R":
            result = self.unsatisfiable(args[1])
        elif op == "W":  # a W b with b never true is G a
            result = self.unsatisfiable(args[1]) and (self.unsatisfiable(args[0]) or self.needs_next(args[0]))
        else:
            result = False
        self._unsatisfiable[f] = result
        return result

    def implies(self, f: Formula, g: Formula) -> bool:
        """Whether ``f`` implies ``g`` at every position of every finite trace (proved syntactically)."""
        if f is g or g.op == "true" or f.op == "false":
            return True
        key = (f, g)
        done = self._implies.get(key)
        if done is not None:
            return done
        self._implies[key] = False  # a cycle through this pair proves nothing
        result = self._prove(f, g)
        self._implies[key] = result
        return result

    def _prove(self, f: Formula, g: Formula) -> bool:
        if g.op == "false":
            return self.unsatisfiable(f)
        fop, fa = f.op, f.args
        gop, ga = g.op, g.args
        # Boolean structure: split the cases that are exact first.
        if fop == "|":
            return all(self.implies(a, g) for a in fa)
        if gop == "&":
            return all(self.implies(f, b) for b in ga)
        if gop == "|" and any(self.implies(f, b) for b in ga):
            return True
        if fop == "&" and any(self.implies(a, g) for a in fa):
            return True
        # What f says about the current position.
        if fop == "G" and self.implies(fa[0], g):  # G a implies a
            return True
        if fop in ("R", "M") and self.implies(fa[1], g):  # a R b and a M b imply b
            return True
        if fop in ("U", "W") and self.implies(fa[0], g) and self.implies(fa[1], g):  # a U b implies a | b
            return True
        # What suffices for g.
        if gop == "F":
            b = ga[0]
            if self.implies(f, b):
                return True
            if fop == "F" and self.implies(fa[0], b):
                return True
            if fop in ("U", "M", "X") and self.implies(fa[-1], g):  # a U b, a M b, X a imply F of b / a
                return True
            return fop == "M" and self.implies(fa[0], g)
        if gop == "G":
            return fop == "G" and self.implies(fa[0], ga[0])
        if gop == "X":
            return fop == "X" and self.implies(fa[0], ga[0])
        if gop == "WX":
            return fop in ("X", "WX") and self.implies(fa[0], ga[0])
        if gop in ("U", "W", "R", "M"):
            a, b = ga
            if gop in ("U", "W") and self.implies(f, b):  # b implies a U b
                return True
            if gop in ("R", "M") and self.implies(f, a) and self.implies(f, b):  # a & b implies a R b
                return True
            if gop in ("W", "R") and fop == "G" and self.implies(fa[0], a if gop == "W" else b):
                return True  # G a implies a W b; G b implies a R b
            if fop == gop or (fop, gop) in (("U", "W"), ("M", "R")):
                return self.implies(fa[0], a) and self.implies(fa[1], b)
        return False

