"""The checked form of a COLD grammar: every name resolved, every word split, every window in seconds.

The checker (:mod:`coldc.cold.checker`) builds it only from a grammar without errors, so later stages —
the lowering to a Lark grammar (:mod:`coldc.cold.lowering`), the code generator, the runtime tables — can
rely on it without re-checking: every reference names an existing rule or lexicon, every variable
is captured, every call matches :mod:`coldrt.cold.library`, every dialog turn names a real rule and slot.
Spans are kept so that later stages can still point at what the author wrote.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType

from coldrt.cold.meaning import Symbol
from coldrt.cold.vocabulary import Multiplicity, Timing, TokenKind, Turn
from coldrt.diagnostics import Span


def _span() -> Span:
    return field(compare=False, repr=False)


@dataclass(frozen=True)
class Modality:
    name: str
    kind: TokenKind
    values: tuple[str, ...]  # target kinds (gesture) or symbols (symbols); () for words
    span: Span = _span()


# --- semantic expressions -------------------------------------------------------------------------


@dataclass(frozen=True)
class Constant:
    value: int | float | str | bool | Symbol | None
    span: Span = _span()


@dataclass(frozen=True)
class VariableRef:
    name: str
    multiplicity: Multiplicity
    span: Span = _span()


@dataclass(frozen=True)
class FieldOf:
    base: Expr
    name: str
    span: Span = _span()


@dataclass(frozen=True)
class RecordOf:
    fields: tuple[tuple[str, Expr], ...]
    span: Span = _span()


@dataclass(frozen=True)
class ListOf:
    items: tuple[Expr, ...]
    span: Span = _span()


@dataclass(frozen=True)
class LibraryCall:
    function: str  # a name in coldrt.cold.library.FUNCTIONS
    arguments: tuple[Expr, ...]
    keywords: tuple[tuple[str, Expr], ...]
    span: Span = _span()


@dataclass(frozen=True)
class Arithmetic:
    operator: str  # "??" (the left value unless it is none), "+", "-", "*", "/"
    left: Expr
    right: Expr
    span: Span = _span()


@dataclass(frozen=True)
class Negate:
    operand: Expr
    span: Span = _span()


@dataclass(frozen=True)
class SoleValue:
    """No action written, one item that has a value (rule, lexicon, gesture, digits): its value."""

    span: Span = _span()


@dataclass(frozen=True)
class MatchedWords:
    """No action written otherwise: the words the alternative matched, joined by single spaces."""

    span: Span = _span()


Expr = (
    Constant | VariableRef | FieldOf | RecordOf | ListOf | LibraryCall | Arithmetic | Negate | SoleValue
    | MatchedWords
)


# --- rule bodies ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class WordTerm:
    word: str  # one lower-case word; a quoted phrase becomes a sequence of these
    span: Span = _span()


@dataclass(frozen=True)
class DigitsTerm:
    """The built-in ``digits``: one word made of digits ("10", "2.5"); its value is that text."""

    span: Span = _span()


@dataclass(frozen=True)
class GestureTerm:
    """A gesture event standing in the token stream (instead of words)."""

    modality: str
    kinds: tuple[str, ...]  # the target kinds accepted (all of the modality's when none were named)
    span: Span = _span()


@dataclass(frozen=True)
class SymbolTerm:
    modality: str
    symbol: str
    span: Span = _span()


@dataclass(frozen=True)
class RuleTerm:
    rule: str
    span: Span = _span()


@dataclass(frozen=True)
class LexiconTerm:
    lexicon: str
    span: Span = _span()


@dataclass(frozen=True)
class SequenceTerm:
    items: tuple[Term, ...]
    span: Span = _span()
    phrase: bool = False  # the words of one quoted text of several words ("this machine"), never split apart


@dataclass(frozen=True)
class ChoiceTerm:
    options: tuple[Term, ...]
    span: Span = _span()


@dataclass(frozen=True)
class RepeatTerm:
    """``?`` is 0..1, ``*`` is 0..many, ``+`` is 1..many (``maximum`` None: no limit)."""

    body: Term
    minimum: int
    maximum: int | None
    span: Span = _span()


@dataclass(frozen=True)
class CaptureTerm:
    variable: str
    body: Term
    span: Span = _span()


@dataclass(frozen=True)
class FusedTerm:
    """An anchor with a gesture bound to it; the gesture is not in the token stream (see Fusion)."""

    anchor: Term
    fusion: int  # index into CheckedGrammar.fusions
    span: Span = _span()


Term = (
    WordTerm | DigitsTerm | GestureTerm | SymbolTerm | RuleTerm | LexiconTerm | SequenceTerm | ChoiceTerm
    | RepeatTerm | CaptureTerm | FusedTerm
)


@dataclass(frozen=True)
class Fusion:
    """One row of the fusion table: which gesture to bind to which anchor, and when it may come.

    ``order`` numbers the fusions of one alternative left to right, so that several gestures in one
    command ("put this there") are bound in the order their anchors were said.
    """

    index: int
    rule: str
    alternative: int  # 0-based, in the rule's order
    order: int
    modality: str
    kinds: tuple[str, ...]
    timing: Timing
    window: float  # seconds, > 0
    variable: str | None
    span: Span = _span()


@dataclass(frozen=True)
class Alternative:
    body: SequenceTerm
    action: Expr
    variables: tuple[tuple[str, Multiplicity], ...]
    span: Span = _span()


@dataclass(frozen=True)
class Rule:
    name: str
    alternatives: tuple[Alternative, ...]
    span: Span = _span()

    def slots(self) -> tuple[str, ...]:
        """The record fields this rule's value can have (its alternatives' record literals)."""
        names: list[str] = []
        for alternative in self.alternatives:
            if isinstance(alternative.action, RecordOf):
                names.extend(key for key, _ in alternative.action.fields if key not in names)
        return tuple(names)


@dataclass(frozen=True)
class LexiconEntry:
    words: tuple[str, ...]  # one phrase, split into words
    value: Expr  # a constant expression; the phrase's own text when none was written
    span: Span = _span()


@dataclass(frozen=True)
class Lexicon:
    name: str
    entries: tuple[LexiconEntry, ...]  # one per phrase; synonyms share a value
    span: Span = _span()


@dataclass(frozen=True)
class Placeholder:
    path: tuple[str, ...]  # "{what.name}" -> ("what", "name"); the first names a slot or `value`


@dataclass(frozen=True)
class Template:
    parts: tuple[str | Placeholder, ...]


@dataclass(frozen=True)
class DialogTurn:
    turn: Turn
    rule: str
    slot: str | None
    utterance: Template | None
    expect: str | None  # the rule an answer must match
    span: Span = _span()


@dataclass(frozen=True)
class Pronunciation:
    """A word's spoken form for the speech recogniser: dictionary words, or ARPAbet phones."""

    word: str
    spoken: tuple[str, ...]  # the words or phones, as written
    phones: bool
    span: Span = _span()


@dataclass(frozen=True)
class CheckedGrammar:
    name: str
    start: str | None  # None: a library of rules and lexicons without a command to parse
    modalities: tuple[Modality, ...]
    lexicons: tuple[Lexicon, ...]
    rules: tuple[Rule, ...]
    fusions: tuple[Fusion, ...]
    dialog: tuple[DialogTurn, ...]
    files: tuple[str, ...]  # the main file first, then every imported file
    fillers: tuple[tuple[str, ...], ...] = ()  # the phrases the parser session skips where it cannot take them
    pronunciations: tuple[Pronunciation, ...] = ()  # the spoken forms of words, from every file

    # Indexed once, on first use: later stages look names up once per reference, so a scan per lookup
    # would make them quadratic in the grammar's size.
    @cached_property
    def rules_by_name(self) -> Mapping[str, Rule]:
        return MappingProxyType({rule.name: rule for rule in self.rules})

    @cached_property
    def _lexicons_by_name(self) -> Mapping[str, Lexicon]:
        return MappingProxyType({lexicon.name: lexicon for lexicon in self.lexicons})

    @cached_property
    def _modalities_by_name(self) -> Mapping[str, Modality]:
        return MappingProxyType({modality.name: modality for modality in self.modalities})

    def rule(self, name: str) -> Rule:
        return self.rules_by_name[name]

    def lexicon(self, name: str) -> Lexicon:
        return self._lexicons_by_name[name]

    def modality(self, name: str) -> Modality:
        return self._modalities_by_name[name]
