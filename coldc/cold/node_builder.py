"""The walk that turns Lark's parse tree into :mod:`coldc.cold.nodes`, and the token helpers every rule uses.

The rules themselves are grouped by grammar area in :mod:`coldc.cold.declaration_nodes`,
:mod:`coldc.cold.pattern_nodes` and :mod:`coldc.cold.expression_nodes`; :mod:`coldc.cold.parser`
combines them into one builder.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from lark import Token, Tree

from coldc.cold import nodes
from coldrt.diagnostics import Diagnostic, Span, error

_ESCAPES = {'"': '"', "\\": "\\", "n": "\n", "t": "\t"}


def token_start(token: Token) -> tuple[int, int]:
    """Where a token starts (line, column); the lexer gives every token its position."""
    assert token.line is not None and token.column is not None, "a lexed token has a position"
    return token.line, token.column


def token_end(token: Token) -> tuple[int, int]:
    """Where a token ends (line, column)."""
    assert token.end_line is not None and token.end_column is not None, "a lexed token has a position"
    return token.end_line, token.end_column


class NodeBuilder:
    """Turns Lark's parse tree into :mod:`coldc.cold.nodes`; bad string escapes become diagnostics.

    One method per tree label (defined by the subclasses), called with the node's extent (the first
    and last token under it, punctuation included) and its children already built, without the
    punctuation and keyword tokens (bottom up, like a Lark ``Transformer``, which took twice as long
    through its generic dispatch). Recursion is safe: ``parse`` refuses trees deeper than it allows.
    """

    def __init__(self, path: str, value_terminals: frozenset[str]):
        self.path = path
        self.diagnostics: list[Diagnostic] = []
        self._handlers: dict[str, Callable[..., Any]] = {}
        self._values = value_terminals

    def build(self, tree: Tree):
        """The node for ``tree``, and the first and last token under it (None for an empty match)."""
        handler = self._handlers.get(tree.data)
        if handler is None:  # the class's function, not a bound method: that would make a reference cycle
            handler = self._handlers[tree.data] = getattr(type(self), tree.data)
        children, first, last = [], None, None
        for child in tree.children:
            if isinstance(child, Tree):
                value, child_first, child_last = self.build(child)
                children.append(value)
                if child_first is None:
                    continue
            else:
                if child.type in self._values:
                    children.append(child)
                child_first = child_last = child
            if first is None:
                first = child_first
            last = child_last
        return handler(self, (first, last), children), first, last

    def _span(self, extent: tuple[Token, Token]) -> Span:
        first, last = extent
        line, column, end_line, end_column = first.line, first.column, last.end_line, last.end_column
        assert line is not None and column is not None and end_line is not None and end_column is not None
        return Span(self.path, line, column, end_line, end_column)

    def _token_span(self, token: Token) -> Span:
        return Span(self.path, *token_start(token), *token_end(token))

    def _name(self, token: Token) -> nodes.WrittenName:
        return nodes.WrittenName(str(token), self._token_span(token))

    def _string(self, token: Token) -> nodes.StringLiteral:
        raw, decoded, index = str(token)[1:-1], [], 0
        while index < len(raw):
            char = raw[index]
            if char == "\\":
                escape = raw[index + 1]
                if escape in _ESCAPES:
                    decoded.append(_ESCAPES[escape])
                else:
                    line, column = token_start(token)
                    position = Span(self.path, line, column + index + 1)
                    self.diagnostics.append(error(
                        f"unknown escape '\\{escape}' in a quoted text (use \\\" \\\\ \\n or \\t)", position))
                index += 2
            else:
                decoded.append(char)
                index += 1
        return nodes.StringLiteral("".join(decoded), self._token_span(token))
