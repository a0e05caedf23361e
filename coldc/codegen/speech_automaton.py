"""The speech grammar's rules -> a minimal deterministic automaton, in pocketsphinx's FSG text format.

pocketsphinx compiles JSGF by expanding every rule reference in place and then closing the null
transitions, so a grammar whose rules are shared by many others grows with every level of sharing:
the example grammars' JSGF (fillers after every word) took pocketsphinx 9 s and 4.4 million
transitions for pick and place, and more memory than the machine has for machine tending. Here each
rule becomes a minimal deterministic automaton once, bottom up, and is copied into the rules that
refer to it already minimal; a cycle of rules that refer to each other at the very end of an
alternative (right recursion, the only recursion a finite-state grammar has) is built as one
automaton in which such a reference is a jump to the rule's start. Fillers are added last, as loops
on every state, when a session starts (:mod:`coldrt.speech.cell_names`), which is the same language as
fillers after every word.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import TypeVar

T = TypeVar("T")

# --- the rules, as the speech grammar writes them ---------------------------------------------------


@dataclass(frozen=True)
class SaidWord:
    word: str


@dataclass(frozen=True)
class Ref:
    rule: str
    tail: bool = True  # nothing follows it up to the end of its alternative


@dataclass(frozen=True)
class Seq:
    items: tuple[Expr, ...]


@dataclass(frozen=True)
class Alt:
    options: tuple[Expr, ...]
    optional: bool = False  # silence is one of the options too


@dataclass(frozen=True)
class Repeat:
    body: Expr
    minimum: int  # 0: "*", 1: "+"


Expr = SaidWord | Ref | Seq | Alt | Repeat


# --- automata -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Automaton:
    """A deterministic automaton: state 0 starts; ``moves[state]`` maps a word to the next state."""

    moves: tuple[tuple[tuple[str, int], ...], ...]  # per state, sorted by word
    finals: frozenset[int]

    @property
    def transitions(self) -> int:
        return sum(len(moves) for moves in self.moves)


class _Nfa:
    """States with word and null transitions, built by :class:`_Builder`."""

    def __init__(self) -> None:
        self.words: list[list[tuple[str, int]]] = []
        self.nulls: list[list[int]] = []

    def state(self) -> int:
        self.words.append([])
        self.nulls.append([])
        return len(self.words) - 1

    def copy(self, automaton: Automaton, start: int) -> int:
        """A copy of ``automaton`` entered from ``start``; the state its accepted paths all lead to."""
        states = [start] + [self.state() for _ in automaton.moves[1:]]
        end = self.state()
        for state, moves in enumerate(automaton.moves):
            self.words[states[state]].extend((word, states[target]) for word, target in moves)
            if state in automaton.finals:
                self.nulls[states[state]].append(end)
        return end

    def closure(self, states: frozenset[int]) -> frozenset[int]:
        seen, work = set(states), list(states)
        while work:
            for target in self.nulls[work.pop()]:
                if target not in seen:
                    seen.add(target)
                    work.append(target)
        return frozenset(seen)

    def determinised(self, start: int, final: int) -> Automaton:
        """The subset construction from ``start``, accepting where ``final`` is reached, minimised."""
        first = self.closure(frozenset({start}))
        index = {first: 0}
        order = [first]
        moves: list[tuple[tuple[str, int], ...]] = []
        for subset in order:
            targets: dict[str, set[int]] = {}
            for state in subset:
                for word, target in self.words[state]:
                    targets.setdefault(word, set()).add(target)
            row = []
            for word in sorted(targets):
                reached = self.closure(frozenset(targets[word]))
                if reached not in index:
                    index[reached] = len(order)
                    order.append(reached)
                row.append((word, index[reached]))
            moves.append(tuple(row))
        finals = frozenset(number for subset, number in index.items() if final in subset)
        return minimised(Automaton(tuple(moves), finals))


def minimised(automaton: Automaton) -> Automaton:
    """The minimal automaton of the same language (Moore's partition refinement), states numbered in
    the order a breadth-first walk from the start meets them, so equal languages give equal automata."""
    block = [1 if state in automaton.finals else 0 for state in range(len(automaton.moves))]
    count = len(set(block))
    while True:
        signatures: dict[tuple, int] = {}
        refined = []
        for state, moves in enumerate(automaton.moves):
            signature = (block[state], tuple((word, block[target]) for word, target in moves))
            refined.append(signatures.setdefault(signature, len(signatures)))
        block = refined
        if len(signatures) == count:
            break
        count = len(signatures)
    number = {block[0]: 0}
    order = [0]
    rows: dict[int, tuple[tuple[str, int], ...]] = {}
    for state in order:
        row = []
        for word, target in automaton.moves[state]:
            if block[target] not in number:
                number[block[target]] = len(order)
                order.append(target)
            row.append((word, number[block[target]]))
        rows[number[block[state]]] = tuple(row)
    return Automaton(tuple(rows[n] for n in range(len(order))),
                     frozenset(number[block[s]] for s in order if s in automaton.finals))


class _Builder:
    """Builds the automata of rules, bottom up over the cycles of rules that refer to each other. A rule
    referred to once and on no cycle is built in place; the others are built once, minimised, and copied."""

    def __init__(self, rules: Mapping[str, Expr], cycles: Mapping[str, int]):
        self.rules = rules
        self.cycles = cycles  # rule -> the number of its cycle (rules in no cycle have none)
        self.built: dict[str, Automaton] = {}
        uses: dict[str, int] = {}
        for expr in rules.values():
            for ref in references(expr):
                uses[ref.rule] = uses.get(ref.rule, 0) + 1
        self.in_place = {rule for rule, count in uses.items() if count == 1 and rule not in cycles}

    def automaton(self, rule: str) -> Automaton:
        if rule not in self.built:
            nfa, entries, final = self.cycle(rule)
            for member, entry in entries.items():
                self.built[member] = nfa.determinised(entry, final)
        return self.built[rule]

    def cycle(self, rule: str) -> tuple[_Nfa, dict[str, int], int]:
        """The automaton of the rule and the rules on its cycle: their entry states, the accepting state."""
        members = [rule]
        if rule in self.cycles:
            members = sorted(name for name, cycle in self.cycles.items() if cycle == self.cycles[rule])
        nfa = _Nfa()
        entries = {member: nfa.state() for member in members}
        final = nfa.state()
        for member in members:
            end = self._expr(nfa, self.rules[member], entries[member], entries)
            if end is not None:
                nfa.nulls[end].append(final)
        return nfa, entries, final

    def _expr(self, nfa: _Nfa, expr: Expr, start: int, entries: Mapping[str, int]) -> int | None:
        """The state after ``expr`` read from ``start``; None after a jump back into the cycle."""
        if isinstance(expr, SaidWord):
            end = nfa.state()
            nfa.words[start].append((expr.word, end))
            return end
        if isinstance(expr, Ref):
            if expr.rule in entries:  # right recursion: the rule's start again
                nfa.nulls[start].append(entries[expr.rule])
                return None
            if expr.rule in self.in_place:
                return self._expr(nfa, self.rules[expr.rule], start, entries)
            return nfa.copy(self.automaton(expr.rule), start)
        if isinstance(expr, Seq):
            at: int | None = start
            for item in expr.items:
                assert at is not None, "only the last item of a sequence jumps back into its cycle"
                at = self._expr(nfa, item, at, entries)
            return at
        if isinstance(expr, Alt):
            end = nfa.state()
            for option in expr.options:
                after = self._expr(nfa, option, start, entries)
                if after is not None:
                    nfa.nulls[after].append(end)
            if expr.optional:
                nfa.nulls[start].append(end)
            return end
        loop = nfa.state()
        nfa.nulls[start].append(loop)
        after = self._expr(nfa, expr.body, loop, entries)
        assert after is not None, "a repetition never jumps back into its cycle"
        nfa.nulls[after].append(loop)
        return after if expr.minimum else loop


def references(expr: Expr) -> Iterator[Ref]:
    """The rule references in ``expr``, in order."""
    if isinstance(expr, Ref):
        yield expr
    elif isinstance(expr, Seq):
        for item in expr.items:
            yield from references(item)
    elif isinstance(expr, Alt):
        for option in expr.options:
            yield from references(option)
    elif isinstance(expr, Repeat):
        yield from references(expr.body)


def compile_rules(rules: Mapping[str, Expr], cycles: Mapping[str, int], start: str) -> str:
    """Rule ``start`` as pocketsphinx's FSG text; ``cycles`` numbers the rules that refer back to themselves.

    The rules ``start`` refers to are minimal automata; ``start`` itself and the rules on its cycle are
    joined by null transitions without being made deterministic: an utterance is a command or a repair
    around any of the grammar's words, and a deterministic automaton of both would give every state of
    the command every word.
    """
    builder = _Builder(rules, cycles)
    builder.in_place.difference_update(ref.rule for ref in references(rules[start]))
    nfa, entries, final = builder.cycle(start)
    return _nfa_text(start, nfa, entries[start], final)


def _nfa_text(name: str, nfa: _Nfa, start: int, final: int) -> str:
    """pocketsphinx's FSG format, states numbered from the start in the order they are reached. States
    joined by a cycle of null transitions are one state (pocketsphinx's search does not end on such a
    cycle; one arises where a repeated rule may say nothing), and the null transitions are closed: a
    state has one to every state its null transitions lead to, so a loader that does not close them
    itself (``Decoder.create_fsg``) searches the same language."""
    same = components({state: nfa.nulls[state] for state in range(len(nfa.words))})
    members: dict[int, list[int]] = {}
    for state in range(len(nfa.words)):
        members.setdefault(same[state], []).append(state)
    nulls = {c: {same[t] for s in group for t in nfa.nulls[s]} - {c} for c, group in members.items()}
    reach: dict[int, set[int]] = {}
    for component in sorted(members, key=lambda c: -len(members[c])):
        _reach(component, nulls, reach)
    number = {same[start]: 0}
    order = [same[start]]
    lines: dict[str, None] = {}

    def numbered(component: int) -> int:
        if component not in number:
            number[component] = len(order)
            order.append(component)
        return number[component]
    for component in order:
        for state in members[component]:
            for word, target in nfa.words[state]:
                lines[f"TRANSITION {number[component]} {numbered(same[target])} 1.0 {word}"] = None
        for target in sorted(reach[component]):
            lines[f"TRANSITION {number[component]} {numbered(target)} 1.0"] = None
    head = [f"FSG_BEGIN {name}", f"NUM_STATES {len(order) + (same[final] not in number)}", "START_STATE 0",
            f"FINAL_STATE {numbered(same[final])}"]
    return "\n".join([*head, *lines, "FSG_END"]) + "\n"


def _reach(component: int, nulls: Mapping[int, set[int]], reach: dict[int, set[int]]) -> set[int]:
    """The states null transitions lead to from ``component``, over the null transitions (acyclic now)."""
    work = [component]
    while work:
        node = work[-1]
        pending = [target for target in nulls[node] if target not in reach]
        if pending:
            work.extend(pending)
            continue
        work.pop()
        if node not in reach:
            reach[node] = set(nulls[node]).union(*(reach[target] for target in nulls[node]))
    return reach[component]


def components(edges: Mapping[T, Iterable[T]]) -> dict[T, int]:
    """The strongly connected components of a graph (Tarjan's, without recursion: grammars are deep),
    numbered by the first node of each the walk reached; every node of ``edges`` has one."""
    index: dict[T, int] = {}
    low: dict[T, int] = {}
    stack: list[T] = []
    component: dict[T, int] = {}
    for root in edges:
        if root in index:
            continue
        index[root] = low[root] = len(index)
        stack.append(root)
        work = [(root, iter(edges[root]))]
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    while (member := stack.pop()) != node:
                        component[member] = index[node]
                    component[node] = index[node]
            elif child not in index:
                index[child] = low[child] = len(index)
                stack.append(child)
                work.append((child, iter(edges[child])))
            elif child not in component:
                low[node] = min(low[node], index[child])
    return component
