"""The COLD syntax tree: what the author wrote, with a source span on every node.

The parser builds these and the formatter prints them back; the checker reads them and builds the
checked form in :mod:`coldc.cold.ir`. Spans are left out of equality (``compare=False``) so that two trees
that say the same thing compare equal wherever they were written — the formatter's round trip relies
on that. Comments are kept (as the ``comments`` before a declaration, alternative or entry) so that
formatting never drops what an author wrote.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from coldrt.diagnostics import Span


def _span() -> Span:
    return field(compare=False, repr=False)


@dataclass(frozen=True)
class WrittenName:
    """An identifier as written (rule, lexicon, modality, variable, field, function, kind)."""

    text: str
    span: Span = _span()


# --- semantic expressions -------------------------------------------------------------------------


@dataclass(frozen=True)
class NumberLiteral:
    text: str  # as written, e.g. "1.50"; the checker turns it into an int or float
    span: Span = _span()


@dataclass(frozen=True)
class StringLiteral:
    value: str  # escapes already decoded
    span: Span = _span()


@dataclass(frozen=True)
class SymbolLiteral:
    name: str  # without the leading '#'
    span: Span = _span()


@dataclass(frozen=True)
class ConstantLiteral:
    word: str  # "none", "true" or "false"
    span: Span = _span()


@dataclass(frozen=True)
class Variable:
    name: str
    span: Span = _span()


@dataclass(frozen=True)
class FieldAccess:
    base: Expression
    name: WrittenName
    span: Span = _span()


@dataclass(frozen=True)
class RecordField:
    key: WrittenName
    value: Expression
    span: Span = _span()


@dataclass(frozen=True)
class RecordLiteral:
    fields: tuple[RecordField, ...]
    span: Span = _span()


@dataclass(frozen=True)
class ListLiteral:
    items: tuple[Expression, ...]
    span: Span = _span()


@dataclass(frozen=True)
class KeywordArgument:
    name: WrittenName
    value: Expression
    span: Span = _span()


@dataclass(frozen=True)
class Call:
    function: WrittenName
    arguments: tuple[Expression, ...]
    keywords: tuple[KeywordArgument, ...]
    span: Span = _span()


@dataclass(frozen=True)
class BinaryOperation:
    operator: str  # "??", "+", "-", "*", "/"
    left: Expression
    right: Expression
    span: Span = _span()


@dataclass(frozen=True)
class Negation:
    operand: Expression
    span: Span = _span()


Expression = (
    NumberLiteral | StringLiteral | SymbolLiteral | ConstantLiteral | Variable | FieldAccess
    | RecordLiteral | ListLiteral | Call | BinaryOperation | Negation
)


# --- rule patterns --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Words:
    """A quoted literal: one word or a phrase of several words separated by spaces."""

    text: str
    span: Span = _span()


@dataclass(frozen=True)
class ReferenceAtom:
    """A rule or lexicon (or the built-in ``digits``) by name."""

    name: WrittenName
    span: Span = _span()


@dataclass(frozen=True)
class GestureAtom:
    """``@point`` or ``@point<object, location>``: one event of a gesture modality."""

    modality: WrittenName
    kinds: tuple[WrittenName, ...]
    span: Span = _span()


@dataclass(frozen=True)
class SymbolToken:
    """``@panel.stop``: one named event of a symbols modality (a button, a joystick direction)."""

    modality: WrittenName
    symbol: WrittenName
    span: Span = _span()


@dataclass(frozen=True)
class Group:
    """``( a | b c )``, or with ``optional`` ``[ a | b c ]``."""

    alternatives: tuple[Sequence, ...]
    optional: bool
    span: Span = _span()


Atom = Words | ReferenceAtom | GestureAtom | SymbolToken | Group


@dataclass(frozen=True)
class FusionClause:
    """``& @point<object>:g within 1.5s before``: a gesture bound to the item it follows."""

    gesture: GestureAtom
    capture: WrittenName | None
    window: str  # as written without the unit, e.g. "1.5" or "-2"
    unit: str  # "s" or "ms"
    timing: str | None  # "before", "during", "after", or None for either side
    span: Span = _span()


@dataclass(frozen=True)
class Item:
    atom: Atom
    capture: WrittenName | None
    quantifier: str | None  # "?", "*", "+"
    fusion: FusionClause | None
    span: Span = _span()


@dataclass(frozen=True)
class Sequence:
    items: tuple[Item, ...]
    span: Span = _span()


# --- declarations ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class GrammarDeclaration:
    name: WrittenName
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class ImportDeclaration:
    path: StringLiteral
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class StartDeclaration:
    rule: WrittenName
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class ModalityDeclaration:
    name: WrittenName
    kind: WrittenName  # words | gesture | symbols (validated by the checker)
    values: tuple[WrittenName, ...]  # target kinds of a gesture modality, symbols of a symbols modality
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class LexiconPhrases:
    phrases: tuple[StringLiteral, ...]
    value: Expression | None  # None: each phrase means its own text
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class LexiconDeclaration:
    name: WrittenName
    entries: tuple[LexiconPhrases, ...]
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class RuleAlternative:
    body: Sequence
    action: Expression | None
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class RuleDeclaration:
    name: WrittenName
    alternatives: tuple[RuleAlternative, ...]
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class DialogEntry:
    """``missing command.where => ask "Where?" expect place;`` and the other dialog turns."""

    turn: WrittenName  # feedback | complete | ambiguous | missing | correction (validated by the checker)
    rule: WrittenName
    slot: WrittenName | None
    utterance_kind: WrittenName | None  # say | ask | confirm
    utterance: StringLiteral | None
    expect: WrittenName | None
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class DialogDeclaration:
    entries: tuple[DialogEntry, ...]
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class FillerKeyword:
    """``default`` (the runtime's default filler list) or ``none`` (no fillers at all) in a filler list."""

    word: str  # "default" or "none"
    span: Span = _span()


FillerItem = StringLiteral | FillerKeyword


@dataclass(frozen=True)
class FillerDeclaration:
    """``filler default, "mate", "could you";``: words the parser session skips where it cannot take them."""

    items: tuple[FillerItem, ...]
    span: Span = _span()
    comments: tuple[str, ...] = ()


@dataclass(frozen=True)
class PronunciationDeclaration:
    """``pronounce "mill1" as "mill one";`` or ``pronounce "infeed" as phones "IH N F IY D";``: how the
    speech recogniser says a word its pronouncing dictionary lacks."""

    word: StringLiteral
    spoken: StringLiteral  # dictionary words, or ARPAbet phones when `phones`
    phones: bool
    span: Span = _span()
    comments: tuple[str, ...] = ()


Declaration = (
    GrammarDeclaration | ImportDeclaration | StartDeclaration | ModalityDeclaration
    | LexiconDeclaration | RuleDeclaration | DialogDeclaration | FillerDeclaration | PronunciationDeclaration
)


@dataclass(frozen=True)
class SourceFile:
    declarations: tuple[Declaration, ...]
    path: str = field(compare=False)
    trailing_comments: tuple[str, ...] = ()
