"""A small JSGF reader for the tests: the subset coldc's speech grammar writes (rule definitions,
alternatives, sequences, groups, optional parts, ``*`` and ``+``, <NULL> and <VOID>, comments), with
acceptance of a word sequence and seeded random sentences. It is independent of coldc, so the tests
check the JSGF text itself, not the code that wrote it."""

from __future__ import annotations

import random
import re
from dataclasses import dataclass

_TOKEN = re.compile(r"\s*(<[^<>]+>|[()\[\]|*+;=]|[^\s()\[\]|*+;=<>]+)")


@dataclass(frozen=True)
class Node:
    kind: str  # "word" | "ref" | "seq" | "alt" | "opt" | "star" | "plus"
    value: str = ""
    items: tuple[Node, ...] = ()


class Jsgf:
    def __init__(self, text: str):
        body = re.sub(r"//[^\n]*", "", text)
        body = re.sub(r"^#JSGF[^;]*;|grammar [^;]*;", "", body.strip())
        self.rules: dict[str, Node] = {}
        self.public: str | None = None
        for statement in body.split(";"):
            if not statement.strip():
                continue
            head, _, expansion = statement.partition("=")
            name = head.split()[-1].strip("<>")
            if head.split()[0] == "public":
                self.public = name
            self.tokens = list(_TOKEN.findall(expansion))
            self.rules[name] = self._alternatives()
            assert not self.tokens, f"left over in <{name}>: {self.tokens}"

    # --- parsing -------------------------------------------------------------------------------------

    def _alternatives(self) -> Node:
        options = [self._sequence()]
        while self.tokens and self.tokens[0] == "|":
            self.tokens.pop(0)
            options.append(self._sequence())
        return options[0] if len(options) == 1 else Node("alt", items=tuple(options))

    def _sequence(self) -> Node:
        items = []
        while self.tokens and self.tokens[0] not in ("|", ")", "]"):
            items.append(self._unary())
        return Node("seq", items=tuple(items))

    def _unary(self) -> Node:
        token = self.tokens.pop(0)
        if token == "(":
            atom = self._alternatives()
            assert self.tokens.pop(0) == ")"
        elif token == "[":
            atom = Node("opt", items=(self._alternatives(),))
            assert self.tokens.pop(0) == "]"
        elif token.startswith("<"):
            atom = Node("ref", token.strip("<>"))
        else:
            atom = Node("word", token)
        while self.tokens and self.tokens[0] in ("*", "+"):
            atom = Node("star" if self.tokens.pop(0) == "*" else "plus", items=(atom,))
        return atom

    # --- acceptance ----------------------------------------------------------------------------------

    def accepts(self, words: list[str] | str, rule: str | None = None) -> bool:
        words = words.split() if isinstance(words, str) else words
        self._words, self._memo, self._active, self._cut = words, {}, set(), set()
        return len(words) in self._ends(Node("ref", rule or self.public or ""), 0)

    def _ends(self, node: Node, at: int) -> frozenset[int]:
        """The positions where ``node`` may end when it starts at ``at``."""
        if node.kind == "word":
            return frozenset({at + 1}) if at < len(self._words) and self._words[at] == node.value else frozenset()
        if node.kind == "ref":
            if node.value == "NULL":
                return frozenset({at})
            if node.value == "VOID":
                return frozenset()
            key = (node.value, at)
            if key in self._memo:
                return self._memo[key]
            if key in self._active:  # a cycle that read no word adds nothing to the rule it left
                self._cut.add(key)
                return frozenset()
            outer, self._cut = self._cut, set()
            self._active.add(key)
            ends = self._ends(self.rules[node.value], at)
            self._active.discard(key)
            if self._cut <= {key}:  # complete: no cycle was cut short in a rule still being read
                self._memo[key] = ends
            self._cut = outer | (self._cut - {key})
            return ends
        if node.kind == "seq":
            ends = frozenset({at})
            for item in node.items:
                ends = frozenset(end for start in ends for end in self._ends(item, start))
            return ends
        if node.kind == "alt":
            return frozenset(end for option in node.items for end in self._ends(option, at))
        body = node.items[0]
        ends = frozenset({at}) if node.kind in ("opt", "star") else frozenset()
        reached = self._ends(body, at)
        ends |= reached
        while node.kind != "opt" and reached:
            reached = frozenset(end for start in reached for end in self._ends(body, start)) - ends
            ends |= reached
        return ends

    # --- random sentences ----------------------------------------------------------------------------

    def sentence(self, rule: str, rng: random.Random, skip: frozenset[str] = frozenset(),
                 limit: int = 40) -> list[str] | None:
        """A random sentence of ``rule`` (None when it grew past ``limit`` words); references to the
        rules in ``skip`` say nothing."""
        words: list[str] = []
        try:
            self._walk(Node("ref", rule), rng, skip, words, limit)
        except OverflowError:
            return None
        return words

    def _walk(self, node: Node, rng: random.Random, skip: frozenset[str], words: list[str], limit: int) -> None:
        if len(words) > limit:
            raise OverflowError
        if node.kind == "word":
            words.append(node.value)
        elif node.kind == "ref":
            if node.value not in skip and node.value not in ("NULL", "VOID"):
                self._walk(self.rules[node.value], rng, skip, words, limit)
        elif node.kind == "seq":
            for item in node.items:
                self._walk(item, rng, skip, words, limit)
        elif node.kind == "alt":
            self._walk(rng.choice(node.items), rng, skip, words, limit)
        else:
            times = {"opt": rng.randint(0, 1), "star": min(rng.randint(0, 3), rng.randint(0, 3)),
                     "plus": 1 + min(rng.randint(0, 2), rng.randint(0, 2))}[node.kind]
            for _ in range(times):
                self._walk(node.items[0], rng, skip, words, limit)
