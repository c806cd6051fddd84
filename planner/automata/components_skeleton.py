"""Propositional skeletons of operands, and their DNF over literals and triggers.

A skeleton is an operand with every temporal subformula replaced by its trigger
(after NNF triggers occur only positively). Skeletons are hash-consed into
integer ids. :meth:`Skeletons.sym_dnf` gives the symbolic DNF of a conjunction
of skeletons (terms of literals and triggers, for the explicit TBA);
:meth:`Skeletons.letter_dnf` evaluates the literals on a letter and gives the
minimal trigger sets (for the on-the-fly network). Both are memoised.

>>> s = Skeletons()
>>> p, q, t = s.lit("p", True), s.lit("q", False), s.trig(0)
>>> f = s.disj(s.conj(p, t), q)
>>> [str(x) for x in s.sym_dnf((f,))]
['!q', 'p & t0']
>>> s.letter_dnf((f,), frozenset({"p", "q"}))
(frozenset({0}),)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, NamedTuple

from planner.errors import BudgetExceededError

__all__ = ["Skeletons", "Term"]


@dataclass(frozen=True, slots=True)
class Term:
    """A conjunction of positive/negative literals and triggers (component positions)."""

    pos: frozenset[str] = frozenset()
    neg: frozenset[str] = frozenset()
    trig: frozenset[int] = frozenset()

    TRUE: ClassVar[Term]

    def conjoin(self, other: Term) -> Term | None:
        """The conjunction, or ``None`` when contradictory."""
        pos, neg = self.pos | other.pos, self.neg | other.neg
        if pos & neg:
            return None
        return Term(pos, neg, self.trig | other.trig)

    def subsumes(self, other: Term) -> bool:
        """Whether ``self`` is implied by ``other`` (``other`` is redundant next to ``self``)."""
        return self.pos <= other.pos and self.neg <= other.neg and self.trig <= other.trig

    def key(self) -> tuple[int, tuple[str, ...], tuple[str, ...], tuple[int, ...]]:
        """A deterministic sort key."""
        size = len(self.pos) + len(self.neg) + len(self.trig)
        return (size, tuple(sorted(self.pos)), tuple(sorted(self.neg)), tuple(sorted(self.trig)))

    def __str__(self) -> str:
        bits = [*sorted(self.pos), *(f"!{p}" for p in sorted(self.neg))]
        bits += [f"t{t}" for t in sorted(self.trig)]
        return " & ".join(bits) or "true"


Term.TRUE = Term()


def _minimal(terms: list[Term]) -> tuple[Term, ...]:
    uniq = sorted(set(terms), key=Term.key)
    kept: list[Term] = []
    for t in uniq:  # by increasing size: a subsuming term comes first
        if not any(k.subsumes(t) for k in kept):
            kept.append(t)
    return tuple(kept)


def _minimal_sets(sets: list[frozenset[int]]) -> tuple[frozenset[int], ...]:
    uniq = sorted(set(sets), key=lambda s: (len(s), sorted(s)))
    kept: list[frozenset[int]] = []
    for s in uniq:
        if not any(k <= s for k in kept):
            kept.append(s)
    return tuple(kept)


class _Node(NamedTuple):
    kind: str  # "const", "lit", "trig", "and", "or"
    a: int = 0  # operand / component id
    b: int = 0
    name: str = ""
    flag: bool = False  # const value / literal polarity


class Skeletons:
    """A hash-consed store of skeleton nodes with memoised DNFs.

    ``max_terms`` bounds the size of any DNF (else :class:`BudgetExceededError`
    with ``budget="max_dnf_terms"``).
    """

    def __init__(self, max_terms: int = 4096) -> None:
        self.max_terms = max_terms
        self._nodes: list[_Node] = []
        self._ids: dict[_Node, int] = {}
        self._map: dict[int, int] = {}
        self._dnf: dict[int, tuple[Term, ...]] = {}
        self._req: dict[tuple[int, ...], tuple[Term, ...]] = {}
        self._ldnf: dict[tuple[int, frozenset[str]], tuple[frozenset[int], ...]] = {}
        self._letter: dict[tuple[tuple[int, ...], frozenset[str]], tuple[frozenset[int], ...]] = {}

    def _node(self, node: _Node) -> int:
        i = self._ids.get(node)
        if i is None:
            i = self._ids[node] = len(self._nodes)
            self._nodes.append(node)
        return i

    def _check(self, n: int) -> None:
        if n > self.max_terms:
            raise BudgetExceededError(
                f"a disjunctive normal form would exceed {self.max_terms} terms",
                budget="max_dnf_terms", limit=self.max_terms,
            )

    def const(self, value: bool) -> int:
        """The skeleton ``true`` or ``false``."""
        return self._node(_Node("const", flag=value))

    def lit(self, name: str, positive: bool) -> int:
        """The literal ``name`` or ``!name``."""
        return self._node(_Node("lit", name=name, flag=positive))

    def trig(self, component: int) -> int:
        """The trigger of a component (by creation id; see :meth:`renumber`)."""
        return self._node(_Node("trig", a=component))

    def conj(self, a: int, b: int) -> int:
        """``a & b``."""
        return self._node(_Node("and", min(a, b), max(a, b)))

    def disj(self, a: int, b: int) -> int:
        """``a | b``."""
        return self._node(_Node("or", min(a, b), max(a, b)))

    def renumber(self, mapping: dict[int, int]) -> None:
        """Name triggers by ``mapping[creation id]`` (e.g. processing positions) from now on."""
        self._map = dict(mapping)
        self._dnf.clear()
        self._req.clear()
        self._ldnf.clear()
        self._letter.clear()

    def _product(self, a: tuple[Term, ...], b: tuple[Term, ...]) -> tuple[Term, ...]:
        self._check(len(a) * len(b))
        out = []
        for x in a:
            for y in b:
                z = x.conjoin(y)
                if z is not None:
                    out.append(z)
        return _minimal(out)

    def dnf(self, skel: int) -> tuple[Term, ...]:
        """The minimal DNF of one skeleton (over literals and triggers)."""
        done = self._dnf.get(skel)
        if done is not None:
            return done
        node = self._nodes[skel]
        out: tuple[Term, ...]
        if node.kind == "const":
            out = (Term.TRUE,) if node.flag else ()
        elif node.kind == "lit":
            lit = frozenset({node.name})
            out = (Term(pos=lit),) if node.flag else (Term(neg=lit),)
        elif node.kind == "trig":
            out = (Term(trig=frozenset({self._map.get(node.a, node.a)})),)
        elif node.kind == "and":
            out = self._product(self.dnf(node.a), self.dnf(node.b))
        else:
            out = _minimal([*self.dnf(node.a), *self.dnf(node.b)])
            self._check(len(out))
        self._dnf[skel] = out
        return out

    def sym_dnf(self, req: tuple[int, ...]) -> tuple[Term, ...]:
        """The minimal DNF of the conjunction of the skeletons ``req`` (``()`` = true)."""
        done = self._req.get(req)
        if done is None:
            done = (Term.TRUE,)
            for s in req:
                done = self._product(done, self.dnf(s))
            self._req[req] = done
        return done

    def _letter_one(self, skel: int, letter: frozenset[str]) -> tuple[frozenset[int], ...]:
        key = (skel, letter)
        done = self._ldnf.get(key)
        if done is not None:
            return done
        node = self._nodes[skel]
        out: tuple[frozenset[int], ...]
        if node.kind == "const":
            out = (frozenset(),) if node.flag else ()
        elif node.kind == "lit":
            out = (frozenset(),) if (node.name in letter) == node.flag else ()
        elif node.kind == "trig":
            out = (frozenset({self._map.get(node.a, node.a)}),)
        elif node.kind == "and":
            out = self._set_product(self._letter_one(node.a, letter),
                                    self._letter_one(node.b, letter))
        else:
            out = _minimal_sets([*self._letter_one(node.a, letter),
                                 *self._letter_one(node.b, letter)])
            self._check(len(out))
        self._ldnf[key] = out
        return out

    def _set_product(
        self, a: tuple[frozenset[int], ...], b: tuple[frozenset[int], ...]
    ) -> tuple[frozenset[int], ...]:
        self._check(len(a) * len(b))
        return _minimal_sets([x | y for x in a for y in b])

    def letter_dnf(
        self, req: tuple[int, ...], letter: frozenset[str]
    ) -> tuple[frozenset[int], ...]:
        """The minimal trigger sets making every skeleton of ``req`` true on ``letter``."""
        key = (req, letter)
        done = self._letter.get(key)
        if done is None:
            done = (frozenset(),)
            for s in req:
                done = self._set_product(done, self._letter_one(s, letter))
                if not done:
                    break
            self._letter[key] = done
        return done
