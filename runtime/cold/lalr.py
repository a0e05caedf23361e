"""Lark's LALR(1) parser over the parse table a generated module embeds, and the terminals it can take.

``coldc`` computes each grammar's LALR(1) table while checking it, so that importing a module builds
no tables (Lark took seconds for that on large grammars); :class:`TableParser` runs Lark's own parser
and tree builder over that table. :class:`Lookahead` answers "what may come next" after every event
without copying the parser once per terminal, as Lark's ``accepts()`` does, and which phrases of
several words a terminal begins there (for the hints a session shows).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from lark import Token, Tree
from lark.grammar import NonTerminal, Rule, Terminal
from lark.lexer import Lexer, LexerState, LexerThread
from lark.parse_tree_builder import ParseTreeBuilder
from lark.parsers.lalr_analysis import IntParseTable, Reduce, Shift
from lark.parsers.lalr_interactive_parser import InteractiveParser
from lark.parsers.lalr_parser import _Parser
from lark.parsers.lalr_parser_state import ParserState

from coldrt.cold.tables import LalrTable


def lark_rule(origin: str, expansion: tuple[str, ...], alias: str | None) -> Rule:
    """A Lark rule with Lark's own conventions for a grammar text: upper-case names are terminals,
    and a terminal whose name starts with ``_`` is left out of trees (``lark.load_grammar``)."""
    symbols = [Terminal(s, filter_out=s.startswith("_")) if s.isupper() else NonTerminal(s) for s in expansion]
    return Rule(NonTerminal(origin), symbols, alias=alias)


class _TokensOnly(Lexer):
    """The lexer of a parser fed token by token: there is never a text to lex."""

    def lex(self, lexer_state: LexerState, parser_state: Any) -> Iterator[Token]:
        raise TypeError("a grammar module's parser is fed tokens, not text")


class TableParser:
    """Lark's LALR(1) parser over an embedded :class:`LalrTable`; it builds the same trees as a
    ``Lark(grammar, parser="lalr")`` for the grammar text, with Lark's own tree builder."""

    def __init__(self, table: LalrTable):
        rules = [lark_rule(origin, expansion, alias) for origin, expansion, alias in table.rules]
        callbacks = ParseTreeBuilder(rules, Tree).create_callback()
        states = {index: {table.symbols[actions[at]]: (Shift, actions[at + 2]) if actions[at + 1] == 0
                          else (Reduce, rules[actions[at + 2]]) for at in range(0, len(actions), 3)}
                  for index, actions in enumerate(table.states)}
        parse_table = IntParseTable(states, {name: start for name, start, _ in table.starts},
                                    {name: end for name, _, end in table.starts})
        self._parser = _Parser(parse_table, callbacks)
        self.rules = rules

    def parse_interactive(self, start: str) -> InteractiveParser:
        """A parser at the start of `start`, fed token by token (there is no text to lex)."""
        return self._parser.parse(LexerThread(_TokensOnly(), None), start, start_interactive=True)


class Lookahead:
    """Which terminals an LALR parser can take next, read off its state stack.

    A terminal of the top state may still be rejected: LALR states reduce on terminals that the state
    a reduction leads to does not take. Lark's ``accepts()`` therefore copies the parser and feeds it
    each terminal. Here each state's actions are grouped once (the terminals it shifts; per rule it
    reduces, the terminals that reduce by it) and each reduction is followed on a copy of the state
    stack for all its terminals at once."""

    def __init__(self, states: dict, continuations: dict | None = None):
        self._states = states  # state -> {symbol: (Shift, state) or (Reduce, rule)}
        self._continuations = continuations or {}  # state -> the terminals continuing a phrase there
        self._grouped: dict = {}  # state -> (terminals it shifts, ((rule length, rule name, terminals), ...))
        self._phrases_after: dict = {}  # (state, terminal) -> the phrases shifting it there begins
        self._phrase_starts: frozenset[str] | None = None

    def accepts(self, parser_state: ParserState) -> set[str]:
        return self._reachable(parser_state.state_stack, None, parser_state.parse_conf.end_state)

    def shifts(self, parser_state: ParserState) -> frozenset[str]:
        """The terminals the top state shifts: those that go on with what is being said, before any
        terminal that first needs a rule ended."""
        return self._group(parser_state.state_stack[-1])[0]

    def phrases(self, parser_state: ParserState, terminal: str) -> tuple[tuple[str, ...], ...]:
        """The terminal sequences that ``terminal`` begins where the parser stands: the terminal alone
        when something other than the next word of a phrase may follow it, and each phrase of several
        words it starts."""
        stack = list(parser_state.state_stack)
        while True:  # the reductions the terminal makes before it is shifted (one way: the table has no conflict)
            action = self._states[stack[-1]].get(terminal)
            if action is None or action[0] is Shift:
                break
            del stack[len(stack) - len(action[1].expansion):]
            stack.append(self._states[stack[-1]][action[1].origin.name][1])
        return self._phrases(stack[-1], terminal)

    def phrase_starts(self) -> frozenset[str]:
        """The terminals that begin a phrase of several words somewhere (the others are words alone)."""
        if self._phrase_starts is None:
            self._phrase_starts = frozenset(symbol for actions in self._states.values()
                                            for symbol, (action, target) in actions.items()
                                            if action is Shift and symbol.isupper() and target in self._continuations)
        return self._phrase_starts

    def _phrases(self, state, terminal: str) -> tuple[tuple[str, ...], ...]:
        known = self._phrases_after.get((state, terminal))
        if known is None:
            known = self._phrases_after[(state, terminal)] = self._phrases_of(state, terminal)
        return known

    def _phrases_of(self, state, terminal: str) -> tuple[tuple[str, ...], ...]:
        action = self._states[state].get(terminal)
        going_on = self._continuations.get(action[1], {}) if action is not None and action[0] is Shift else {}
        if not going_on:
            return ((terminal,),)
        after = action[1]
        alone = any(symbol.isupper() and symbol not in going_on for symbol in self._states[after])
        found: list[tuple[str, ...]] = [(terminal,)] if alone else []
        for word in sorted(going_on):
            found.extend((terminal, *rest) for rest in self._phrases(after, word))
        return tuple(found)

    def _reachable(self, stack: list, candidates: frozenset[str] | None, end_state) -> set[str]:
        """The terminals among ``candidates`` (None: any) that the parser with this state stack shifts,
        or, for ``$END``, that reduce it to the end state (where Lark's ``feed_eof`` stops).

        Each reduction is followed without copying the stack, which is as deep as the command is long:
        a simulated stack is the first ``kept`` states of ``stack`` and the states pushed on them."""
        found: set[str] = set()
        pending: list[tuple[int, tuple, frozenset[str] | None]] = [(len(stack), (), candidates)]
        while pending:
            kept, pushed, wanted = pending.pop()
            shifts, reductions = self._group(pushed[-1] if pushed else stack[kept - 1])
            found |= shifts if wanted is None else shifts & wanted
            for size, rule, terminals in reductions:
                if wanted is not None:
                    terminals &= wanted
                if not terminals:
                    continue
                if size <= len(pushed):
                    below_kept, below = kept, pushed[:len(pushed) - size]
                else:
                    below_kept, below = kept - (size - len(pushed)), ()
                goto = self._states[below[-1] if below else stack[below_kept - 1]][rule][1]
                if goto == end_state and "$END" in terminals:
                    found.add("$END")
                    terminals = terminals - {"$END"}
                if terminals:
                    pending.append((below_kept, (*below, goto), terminals))
        return found

    def _group(self, state) -> tuple[frozenset[str], tuple[tuple[int, str, frozenset[str]], ...]]:
        grouped = self._grouped.get(state)
        if grouped is None:
            shifts: set[str] = set()
            reducing: dict[Rule, set[str]] = {}
            for symbol, (action, argument) in self._states[state].items():
                if not symbol.isupper():
                    continue  # a rule's goto, not a terminal (Lark's own test)
                if action is Shift:
                    shifts.add(symbol)
                else:
                    reducing.setdefault(argument, set()).add(symbol)
            grouped = (frozenset(shifts), tuple((len(rule.expansion), rule.origin.name, frozenset(terminals))
                                                for rule, terminals in reducing.items()))
            self._grouped[state] = grouped
        return grouped

