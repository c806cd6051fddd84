"""Timed words and what MITL formulas mean on them: the exact reference of the planner.

This layer holds the exact-number helpers every bound and duration goes through
(:mod:`~planner.logic.numbers`: text, integers and Fractions in, Fractions out, floats refused),
the timed words (:mod:`~planner.logic.words`: finite words and lasso words ``u·v^ω`` with exact
times) and their semantics: the pointwise evaluator of a formula on a lasso word
(:mod:`~planner.logic.semantics`) and the four-valued verdicts on a finite prefix
(:mod:`~planner.logic.semantics_finite`). It imports only :mod:`grammar` and
:mod:`planner.errors` (the planner's one exception root, shared by all three layers): the
automata (:mod:`planner.automata`) and the search (:mod:`planner.search`) build on it, never
the other way round, and every run the planner returns is certified by :func:`holds`.
"""

from __future__ import annotations

from planner.logic.numbers import (
    HARD_BOUNDS,
    NumberBounds,
    NumberBoundsError,
    NumberLike,
    check_number,
    exact,
)
from planner.logic.semantics import (
    FiniteEvaluator,
    Kleene,
    LassoEvaluator,
    Verdict,
    evaluate_finite,
    finite_truth_vector,
    holds,
    truth_vector,
)
from planner.logic.words import (
    FiniteWord,
    LassoWord,
    Letter,
    LetterLike,
    TimeLike,
    as_letter,
    as_time,
)

__all__ = [
    "HARD_BOUNDS",
    "FiniteEvaluator",
    "FiniteWord",
    "Kleene",
    "LassoEvaluator",
    "LassoWord",
    "Letter",
    "LetterLike",
    "NumberBounds",
    "NumberBoundsError",
    "NumberLike",
    "TimeLike",
    "Verdict",
    "as_letter",
    "as_time",
    "check_number",
    "evaluate_finite",
    "exact",
    "finite_truth_vector",
    "holds",
    "truth_vector",
]
