"""COLD text -> syntax tree (:mod:`coldc.cold.nodes`), or a syntax error explained in COLD's terms.

COLD's own grammar is ``cold.lark`` (LALR(1) with a contextual lexer, so words such as ``start``
or ``after`` are keywords only where a keyword can stand). Lark's error objects are translated
here into one diagnostic that says what was expected, never a parser-generator dump.
"""

from __future__ import annotations

import re
import threading
from dataclasses import replace
from functools import lru_cache
from pathlib import Path
from typing import TypeVar

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken
from lark.lexer import PatternStr

from coldc.cold import nodes
from coldc.cold.declaration_nodes import DeclarationNodes, DialogNodes
from coldc.cold.expression_nodes import ExpressionNodes
from coldc.cold.node_builder import token_start
from coldc.cold.pattern_nodes import PatternNodes
from coldrt.diagnostics import Diagnostic, Span, error

# Terminals whose pattern is a regular expression, described for a grammar author.
_TERMINAL_WORDS = {
    "NAME": "a name",
    "STRING": 'a quoted text such as "pick"',
    "SYMBOL": "a symbol such as #red",
    "NUMBER": "a number",
    "DURATION": "a duration such as 1.5s or 300ms",
    "QUANTIFIER": "'?', '*' or '+'",
    "$END": "the end of the file",
}
_DECLARATION_KEYWORDS = {"GRAMMAR", "IMPORT", "START", "MODALITY", "LEXICON", "RULE", "DIALOG", "FILLER", "PRONOUNCE",
                         "$END"}

_MAX_DEPTH = 150  # parse-tree levels; keeps every later stage's recursion far from Python's limit

_comment_sink = threading.local()


def _collect_comment(token: Token) -> None:
    _comment_sink.comments.append(token)


def _grammar_text() -> str:
    return (Path(__file__).with_name("cold.lark")).read_text(encoding="utf-8")


@lru_cache(maxsize=1)
def _lark() -> Lark:
    """Every token stays in the tree and positions come from the tokens (see
    :class:`coldc.cold.node_builder.NodeBuilder`): Lark's own position propagation took half of its
    parsing time."""
    return Lark(
        _grammar_text(), parser="lalr", lexer="contextual", keep_all_tokens=True,
        maybe_placeholders=False, lexer_callbacks={"COMMENT": _collect_comment},
    )


@lru_cache(maxsize=1)
def _value_terminals() -> frozenset[str]:
    """The terminals cold.lark defines by name (NAME, STRING, ...): the tokens whose text the builder
    reads; the others are punctuation and keywords, which only mark positions."""
    return frozenset(re.findall(r"^([A-Z][A-Z_]*)\s*:", _grammar_text(), re.MULTILINE))


def parse(text: str, path: str) -> tuple[nodes.SourceFile | None, tuple[Diagnostic, ...]]:
    """Parse one COLD file; on a syntax error return ``None`` and that error as a diagnostic."""
    _comment_sink.comments = []
    try:
        tree = _lark().parse(text)
    except UnexpectedInput as problem:
        return None, (_explain(problem, path),)
    finally:
        comments = _comment_sink.comments
        _comment_sink.comments = []
    deep = _too_deep(tree)
    if deep is not None:
        first = _first_token(deep)
        span = Span(path, *token_start(first)) if first is not None else Span(path, 1, 1)
        return None, (error(f"groups or expressions are nested more than {_MAX_DEPTH} levels deep here;"
                            " split them into rules", span),)
    builder = _SyntaxTreeBuilder(path, _value_terminals())
    source, _, _ = builder.build(tree)
    if builder.diagnostics:
        return None, tuple(builder.diagnostics)
    return _attach_comments(source, comments), ()


def _too_deep(tree: Tree) -> Tree | None:
    """The first node found deeper than _MAX_DEPTH levels (searched without recursion), or None."""
    pending = [(tree, 1)]
    while pending:
        node, depth = pending.pop()
        if depth > _MAX_DEPTH:
            return node
        pending.extend((child, depth + 1) for child in node.children if isinstance(child, Tree))
    return None


def _first_token(tree: Tree) -> Token | None:
    """The first token under ``tree`` (searched without recursion), or None for an empty match."""
    pending: list[Tree | Token] = [tree]
    while pending:
        node = pending.pop()
        if isinstance(node, Token):
            return node
        pending.extend(reversed(node.children))
    return None


# --- syntax errors ---------------------------------------------------------------------------------


def _describe_terminal(name: str) -> str:
    if name in _TERMINAL_WORDS:
        return _TERMINAL_WORDS[name]
    definition = next((t for t in _lark().terminals if t.name == name), None)
    if definition is not None and isinstance(definition.pattern, PatternStr):
        return f"'{definition.pattern.value}'"
    return name.lower()


def _either(descriptions: list[str]) -> str:
    if len(descriptions) == 1:
        return descriptions[0]
    return ", ".join(descriptions[:-1]) + " or " + descriptions[-1]


def _explain(problem: UnexpectedInput, path: str) -> Diagnostic:
    line, column = max(problem.line, 1), max(problem.column, 1)
    span = Span(path, line, column, line, column + 1)
    if isinstance(problem, UnexpectedCharacters):
        if problem.char == '"':
            return error('unterminated text: a quoted text must end with " on the same line', span)
        return error(f"unexpected character {problem.char!r}", span)
    if isinstance(problem, UnexpectedToken):
        expected = sorted(problem.expected)
        token = problem.token
        found = _TERMINAL_WORDS["$END"] if token.type == "$END" else f"'{token}'"
        if token.type != "$END":
            span = Span(path, line, column, token.end_line or line, token.end_column or column + 1)
        previous = (problem.token_history or [None])[-1]
        if token.type == "DURATION" and previous is not None and previous == "within":
            span = Span(path, previous.line, previous.column, previous.end_line, previous.end_column)
            return error("a window belongs to a gesture fused with words: write '&' and the gesture before"
                         ' it, as in "this" & @point<object>:g within 1.5s', span)
        if "SEMICOLON" in expected and "VBAR" in expected:
            return error(f"expected ';' or '|' after the alternative, found {found}", span)
        if "SEMICOLON" in expected and token.type in _DECLARATION_KEYWORDS:
            return error(f"expected ';' at the end of the declaration, found {found}", span)
        described = sorted({_describe_terminal(name) for name in expected})
        return error(f"expected {_either(described)}, found {found}", span)
    return error("unexpected end of the file", span)


# --- tree -> nodes ---------------------------------------------------------------------------------


class _SyntaxTreeBuilder(DeclarationNodes, DialogNodes, PatternNodes, ExpressionNodes):
    """All of COLD's tree labels, one grammar area per base class."""


# --- comments --------------------------------------------------------------------------------------

_Commented = TypeVar("_Commented", nodes.RuleAlternative, nodes.LexiconPhrases, nodes.DialogEntry)


class _Comments:
    """Hands out the comments written before a position, in source order."""

    def __init__(self, tokens: list[Token]):
        self._pending = sorted(tokens, key=lambda t: (t.line, t.column))

    def before(self, span: Span) -> tuple[str, ...]:
        taken = []
        while self._pending and (self._pending[0].line, self._pending[0].column) < (span.line, span.col):
            taken.append(str(self._pending.pop(0))[2:].rstrip())
        return tuple(taken)

    def attach(self, parts: tuple[_Commented, ...]) -> tuple[_Commented, ...]:
        """The alternatives or entries of a declaration, each with the comments written before it."""
        return tuple(replace(part, comments=self.before(part.span)) for part in parts)

    def rest(self) -> tuple[str, ...]:
        taken = tuple(str(t)[2:].rstrip() for t in self._pending)
        self._pending = []
        return taken


def _attach_comments(source: nodes.SourceFile, tokens: list[Token]) -> nodes.SourceFile:
    """Give each declaration, alternative and entry the comments written just before it."""
    comments = _Comments(tokens)
    declarations = []
    for declaration in source.declarations:
        declaration = replace(declaration, comments=comments.before(declaration.span))
        if isinstance(declaration, nodes.RuleDeclaration):
            declaration = replace(declaration, alternatives=comments.attach(declaration.alternatives))
        elif isinstance(declaration, nodes.LexiconDeclaration):
            declaration = replace(declaration, entries=comments.attach(declaration.entries))
        elif isinstance(declaration, nodes.DialogDeclaration):
            declaration = replace(declaration, entries=comments.attach(declaration.entries))
        declarations.append(declaration)
    return replace(source, declarations=tuple(declarations), trailing_comments=comments.rest())

