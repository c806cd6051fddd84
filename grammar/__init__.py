"""MITL syntax: the Lark grammar, the AST, the parser, printers and normal forms."""

from grammar.ast import (
    FULL,
    Always,
    And,
    BoolConst,
    Eventually,
    Formula,
    Iff,
    Implies,
    Interval,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
)
from grammar.errors import (
    FormulaError,
    FormulaSyntaxError,
    FormulaTooDeepError,
    FormulaTooLongError,
    IntervalError,
)
from grammar.parser import parse

__all__ = [
    "FULL",
    "Always",
    "And",
    "BoolConst",
    "Eventually",
    "Formula",
    "FormulaError",
    "FormulaSyntaxError",
    "FormulaTooDeepError",
    "FormulaTooLongError",
    "Iff",
    "Implies",
    "Interval",
    "IntervalError",
    "Next",
    "Not",
    "Or",
    "Prop",
    "Release",
    "Until",
    "WeakNext",
    "parse",
]
