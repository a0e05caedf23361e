"""Evaluation of semantic actions over a parse tree: the values of a frame and where they came from.

A session evaluates the tree of a complete command, and the completed parts of a partial one, after
every event; fused gestures are bound to their anchors' words here (:class:`GestureBinder`), as they
are not tokens. What a subtree evaluated to is remembered from one update to the next
(:class:`EvaluationMemo`), so each event costs only the trees it created.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass

from lark import Token, Tree

from coldrt.cold import shapes
from coldrt.cold.compiled import CompiledGrammar, Match
from coldrt.cold.events import Event, Gesture, Press
from coldrt.cold.meaning import Symbol, Value
from coldrt.cold.tables import FusionSpec
from coldrt.cold.vocabulary import Multiplicity, Timing


@dataclass(frozen=True)
class OpenAnchor:
    """A fused anchor that no held gesture filled: its fusion row and its words' start and end, so
    that a dialog can ask for the gesture and bind a late one to it."""

    fusion: FusionSpec
    start: float
    end: float


class GestureBinder:
    """Binds held gestures to fused anchors: the closest unused one inside the anchor's window."""

    def __init__(self, events: list[Event], held: list[int]):
        self.events = events
        self.unused = list(held)
        self.unfilled: list[OpenAnchor] = []  # anchors whose window held no fitting gesture

    def bind(self, fusion: FusionSpec, first: Event, last: Event) -> Value:
        start, end = first.time, last.finish
        low = start - fusion.window if fusion.timing != Timing.AFTER else end
        high = end + fusion.window if fusion.timing != Timing.BEFORE else start
        best: tuple[float, int, Gesture] | None = None
        for index in self.unused:
            event = self.events[index]
            if not isinstance(event, Gesture) or event.modality != fusion.modality or \
                    event.target.kind not in fusion.kinds:
                continue
            if low <= event.time <= high:
                distance = 0.0 if start <= event.time <= end else min(abs(event.time - start), abs(event.time - end))
                if best is None or distance < best[0]:
                    best = (distance, index, event)
        if best is None:
            self.unfilled.append(OpenAnchor(fusion, start, end))
            return None
        self.unused.remove(best[1])
        return best[2].target

    def unbound(self) -> tuple[Gesture, ...]:
        """The held gestures no anchor took."""
        return tuple(event for event in (self.events[index] for index in self.unused) if isinstance(event, Gesture))


@dataclass(frozen=True)
class Origin:
    """Which rule alternative computed a value of a frame, and which of its optional captures were
    absent: what a dialog needs to tell a slot left open by the user from one a rule sets to none."""

    value: Value
    rule: str
    alternative: int
    empty_optionals: tuple[int, ...]  # indices into RuleInfo.variables[alternative]


class _Known:
    """What evaluating one subtree gave: its words and, unless a fused anchor in it bound a gesture
    (which depends on the gestures held and on what was bound before it), its value and the origins
    evaluating it added."""

    __slots__ = ("tree", "words", "result")

    def __init__(self, tree: Tree):
        self.tree = tree  # kept alive, so that no other tree can take its id while it is filed under it
        self.words: tuple[str, ...] | None = None
        self.result: tuple[Value, tuple[Origin, ...]] | None = None


class EvaluationMemo:
    """What a session's evaluations found out about subtrees, kept from one update to the next. The
    parser keeps the trees of completed parts as they are (see `CompiledGrammar.snapshot`), and a
    tree's words and value do not depend on what comes after it, so each update evaluates only the
    trees the last event created. Only what the previous update used is kept."""

    def __init__(self):
        self._previous: dict[int, _Known] = {}
        self._current: dict[int, _Known] = {}

    def next_update(self) -> None:
        self._previous, self._current = self._current, {}

    def known(self, tree: Tree) -> _Known:
        found = self._current.get(id(tree))
        if found is None:
            found = self._previous.get(id(tree)) or _Known(tree)
            self._current[id(tree)] = found
        return found


class Evaluation:
    """One evaluation of a parse tree (or of the completed parts of a partial parse)."""

    def __init__(self, grammar: CompiledGrammar, events: list[Event], binder: GestureBinder, memo: EvaluationMemo):
        self.grammar = grammar
        self.events = events
        self.binder = binder
        self.memo = memo
        self.origins: list[Origin] = []
        self._bindings = 0  # fused anchors evaluated so far

    def alternative(self, tree: Tree) -> Value:
        """The value of a rule alternative's tree. Rules nest as deep as the command is long (a chain
        of pieces is a right-recursive rule), so the alternatives under it are evaluated from a stack
        of their evaluations rather than by recursion: each yields the subtree it needs and is sent
        its value; only the nesting of shapes inside one alternative, which the grammar bounds, uses
        Python's stack."""
        running: list[Generator[Tree, Value, Value]] = [self._alternative(tree)]
        value: Value = None
        while running:
            try:
                subtree = running[-1].send(value)
            except StopIteration as finished:
                running.pop()
                value = finished.value
                continue
            running.append(self._alternative(subtree))
            value = None
        return value

    def _alternative(self, tree: Tree) -> Generator[Tree, Value, Value]:
        known = self.memo.known(tree)
        if known.result is not None:
            value, origins = known.result
            self.origins.extend(origins)
            return value
        bindings, first_origin = self._bindings, len(self.origins)
        spec = self.grammar.alternatives[tree.data]
        variables: list = [[] if m == Multiplicity.LIST else None for m in spec.multiplicities]
        _, values = yield from self._sequence(spec.shape, tree.children, 0, variables)
        frozen = tuple(tuple(v) if isinstance(v, list) else v for v in variables)
        sole = values[0] if len(values) == 1 else None
        value = self.grammar.actions[spec.action](Match(frozen, sole, self._words([tree])))
        empty = tuple(i for i, m in enumerate(spec.multiplicities) if m == Multiplicity.OPTIONAL and frozen[i] is None)
        self.origins.append(Origin(value, spec.rule, spec.index, empty))
        if self._bindings == bindings:
            known.result = (value, tuple(self.origins[first_origin:]))
        return value

    def _sequence(self, items: tuple, children: list, position: int,
                  variables: list) -> Generator[Tree, Value, tuple[int, list]]:
        values = []
        for shape in items:
            position, value = yield from self._item(shape, children, position, variables)
            values.append(value)
        return position, values

    def _item(self, shape: tuple, children: list, position: int,
              variables: list) -> Generator[Tree, Value, tuple[int, Value]]:
        kind = shape[0]
        if kind == shapes.SEQUENCE:
            end, _ = yield from self._sequence(shape[1], children, position, variables)
            return end, " ".join(self._words(children[position:end]))
        if kind == shapes.CAPTURE:
            end, value = yield from self._item(shape[2], children, position, variables)
            slot = shape[1]
            if isinstance(variables[slot], list):
                variables[slot].append(value)
            else:
                variables[slot] = value
            return end, value
        child = children[position]
        if kind == shapes.TOKEN:
            return position + 1, self._token_value(child)
        if kind == shapes.RULE:
            return position + 1, (yield child)
        if kind == shapes.LEXICON:
            return position + 1, self.grammar.entry_values[child.data]
        if kind == shapes.GESTURE_KINDS:
            return position + 1, self._token_value(child.children[0])
        if kind == shapes.GROUP:
            identities = tuple(self.grammar.child_identity(c) for c in child.children)
            option = next(o for o in shape[2] if self.grammar.signatures[id(o)] == identities)
            yield from self._sequence(option, child.children, 0, variables)
        elif kind == shapes.OPTIONAL:
            if not child.children:
                return position + 1, None  # an optional part that is absent has no value
            yield from self._sequence((shape[2],), child.children, 0, variables)
        elif kind == shapes.REPETITION:
            for body in _repetitions(child, shape[1]):
                yield from self._sequence((shape[2],), body, 0, variables)
        elif kind == shapes.FUSED:
            yield from self._sequence((shape[4],), child.children, 0, variables)
            self._bindings += 1
            tokens = _tokens(child.children)
            fusion = self.grammar.description.fusions[shape[2]]
            target = self.binder.bind(fusion, self._event(tokens[0]), self._event(tokens[-1]))
            if shape[3] >= 0:
                if isinstance(variables[shape[3]], list):
                    variables[shape[3]].append(target)
                else:
                    variables[shape[3]] = target
        else:
            raise ValueError(f"unknown shape {kind!r} in the grammar tables")
        return position + 1, " ".join(self._words([child]))

    def _token_value(self, token: Token) -> Value:
        if token.type in self.grammar.wordlike:
            return str(token)
        event = self._event(token)
        if isinstance(event, Gesture):
            return event.target
        assert isinstance(event, Press), "a word's token is word-like"
        return Symbol(event.symbol)

    def _event(self, token: Token) -> Event:
        """The event a token was made from: the session numbers each token by its event."""
        assert token.start_pos is not None, "the session gives every token its event's index"
        return self.events[token.start_pos]

    def _words(self, children: list) -> tuple[str, ...]:
        """The words among these children's tokens (every alternative and group asks for the words
        under it, so each subtree's are collected once, deepest first, from a stack)."""
        words: list[str] = []
        for child in children:
            if isinstance(child, Token):
                if child.type in self.grammar.wordlike:
                    words.append(str(child))
            else:
                words.extend(self._subtree_words(child))
        return tuple(words)

    def _subtree_words(self, tree: Tree) -> tuple[str, ...]:
        known = self.memo.known(tree)
        pending = [tree]
        while known.words is None:
            node = pending[-1]
            unknown = [c for c in node.children if isinstance(c, Tree) and self.memo.known(c).words is None]
            if unknown:
                pending.extend(reversed(unknown))
                continue
            pending.pop()
            self.memo.known(node).words = self._words(node.children)  # its subtrees' words are known now
        return known.words


def _tokens(children: list) -> list[Token]:
    found: list[Token] = []
    for child in children:
        if isinstance(child, Token):
            found.append(child)
        else:
            found.extend(child.scan_values(lambda value: isinstance(value, Token)))
    return found


def _repetitions(tree: Tree, helper: str) -> list[list]:
    """The bodies of a left-recursive repetition ``r: body | r body`` (or ``r: | r body``), in order."""
    bodies = []
    node = tree
    while node.children and isinstance(node.children[0], Tree) and node.children[0].data == helper:
        bodies.append(node.children[1:])
        node = node.children[0]
    if node.children:
        bodies.append(node.children)
    return bodies[::-1]

