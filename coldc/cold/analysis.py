"""Properties of a checked grammar as a whole, and what the LALR(1) parser strategy cannot handle.

Generated parsers are Lark LALR(1) parsers fed one token at a time. For them:

- left recursion is fine (an LR parser reduces it without growing its stack) and so are empty
  alternatives, as long as one token of lookahead decides every step;
- a rule that can never be completed (every alternative needs the rule again) matches nothing;
- a rule that derives itself without consuming a token, or a repetition whose body can be empty,
  makes the parse endlessly ambiguous;
- a fused gesture needs an anchor that consumes a token, and a `during` window needs anchor words
  (gestures and symbols are instants, there is nothing to overlap);
- anything else LALR(1) cannot decide — a word where a phrase could end or go on, the same words
  read as two different rules — is found by building Lark's LALR tables from :mod:`coldc.cold.lowering`
  and explained with the COLD rules and the word where they clash.
"""

from __future__ import annotations

from collections import defaultdict, deque
from collections.abc import Iterator
from dataclasses import dataclass

from lark.common import ParserConf
from lark.exceptions import GrammarError
from lark.grammar import NonTerminal, Rule, Symbol
from lark.parsers.grammar_analysis import LR0ItemSet, RulePtr
from lark.parsers.lalr_analysis import LALR_Analyzer

from coldc.cold import ir
from coldc.cold.lowering import LarkRuleOrigin, LoweredGrammar, lower
from coldrt.cold.lalr import lark_rule
from coldrt.cold.tables import LalrTable
from coldrt.cold.vocabulary import Timing
from coldrt.diagnostics import Diagnostic, error, warning


@dataclass(frozen=True)
class Analysis:
    """What the whole-grammar analysis found, and what it built on the way that the code generator
    reuses rather than building again: the lowered grammar and its LALR(1) tables."""

    diagnostics: tuple[Diagnostic, ...]
    lowered: LoweredGrammar | None = None  # None: stopped before lowering (an error, or no start rule)
    table: LalrTable | None = None  # None: not lowered, or the tables have conflicts


def analyse(grammar: ir.CheckedGrammar) -> Analysis:
    """The analysis of a grammar whose names all resolve (the checker found no error)."""
    nullable = _fixpoint(grammar, words=False, events=False)
    problems = _never_completed(grammar) + _self_derivations(grammar, nullable)
    problems += _empty_repetitions(grammar, nullable) + _fusion_anchors(grammar, nullable)
    if problems or grammar.start is None:
        return Analysis(tuple(problems))
    if grammar.start in nullable:
        start = grammar.rule(grammar.start)
        problems.append(warning(f"the start rule '{start.name}' accepts an empty command", start.span))
    lowered = lower(grammar, entry_rules(grammar), reachable(grammar))
    conflicts, table = lalr_tables(lowered)
    return Analysis(tuple(problems + conflicts), lowered, table)


def entry_rules(grammar: ir.CheckedGrammar) -> tuple[str, ...]:
    """Where parsing starts: the start rule, then each rule a dialog turn expects as an answer."""
    names = [grammar.start] if grammar.start else []
    for turn in grammar.dialog:  # several turns may expect the same rule: it is one entry
        if turn.expect and turn.expect not in names:
            names.append(turn.expect)
    return tuple(names)


def reachable(grammar: ir.CheckedGrammar) -> set[str]:
    """The rules and lexicons the entry rules use, directly or through other rules."""
    seen: set[str] = set()
    pending = list(entry_rules(grammar))
    while pending:
        name = pending.pop()
        if name in seen:
            continue
        seen.add(name)
        if name in grammar.rules_by_name:
            for alternative in grammar.rule(name).alternatives:
                for term in walk(alternative.body):
                    if isinstance(term, ir.RuleTerm):
                        pending.append(term.rule)
                    elif isinstance(term, ir.LexiconTerm):
                        pending.append(term.lexicon)
    return seen


def walk(term: ir.Term) -> Iterator[ir.Term]:
    """``term`` and every term inside it, outermost first (from a stack: nested generators cost a
    frame per level for every term they pass up)."""
    pending = [term]
    while pending:
        term = pending.pop()
        yield term
        if isinstance(term, ir.SequenceTerm):
            pending.extend(reversed(term.items))
        elif isinstance(term, ir.ChoiceTerm):
            pending.extend(reversed(term.options))
        elif isinstance(term, (ir.RepeatTerm, ir.CaptureTerm)):
            pending.append(term.body)
        elif isinstance(term, ir.FusedTerm):
            pending.append(term.anchor)


def _holds(term: ir.Term, rules: set[str], words: bool, events: bool) -> bool:
    """Whether `term` can match some token string that satisfies a property.

    `words`/`events`: whether a word (lexicon, digits) / a gesture or symbol may appear in it;
    `rules`: the rules known to have the property. (False, False) asks "can it match nothing at all",
    (False, True) "can it match without a word", (True, True) "can it be completed at all".
    """
    if isinstance(term, (ir.WordTerm, ir.DigitsTerm, ir.LexiconTerm)):
        return words
    if isinstance(term, (ir.GestureTerm, ir.SymbolTerm)):
        return events
    if isinstance(term, ir.RuleTerm):
        return term.rule in rules
    if isinstance(term, ir.SequenceTerm):
        return all(_holds(item, rules, words, events) for item in term.items)
    if isinstance(term, ir.ChoiceTerm):
        return any(_holds(option, rules, words, events) for option in term.options)
    if isinstance(term, ir.RepeatTerm):
        return term.minimum == 0 or _holds(term.body, rules, words, events)
    if isinstance(term, ir.CaptureTerm):
        return _holds(term.body, rules, words, events)
    return _holds(term.anchor, rules, words, events)


def _fixpoint(grammar: ir.CheckedGrammar, words: bool, events: bool) -> set[str]:
    found: set[str] = set()
    changed = True
    while changed:
        changed = False
        for rule in grammar.rules:
            if rule.name not in found and any(_holds(a.body, found, words, events) for a in rule.alternatives):
                found.add(rule.name)
                changed = True
    return found


def _never_completed(grammar: ir.CheckedGrammar) -> list[Diagnostic]:
    completable = _fixpoint(grammar, words=True, events=True)
    problems = []
    for rule in grammar.rules:
        if rule.name not in completable:
            needed = sorted({t.rule for a in rule.alternatives for t in walk(a.body)
                             if isinstance(t, ir.RuleTerm) and t.rule not in completable})
            listed = ", ".join(f"'{name}'" for name in needed)
            problems.append(error(f"rule '{rule.name}' can never be completed: every alternative needs {listed}"
                                  " again, and no alternative ends without it", rule.span))
    return problems


def _alone(term: ir.Term, nullable: set[str]) -> set[str]:
    """The rules `term` can turn into with nothing else around them (everything else empty)."""
    if isinstance(term, ir.RuleTerm):
        return {term.rule}
    if isinstance(term, ir.SequenceTerm):
        found: set[str] = set()
        for index, item in enumerate(term.items):
            others = term.items[:index] + term.items[index + 1:]
            if all(_holds(other, nullable, False, False) for other in others):
                found |= _alone(item, nullable)
        return found
    if isinstance(term, ir.ChoiceTerm):
        return set().union(*(_alone(option, nullable) for option in term.options))
    if isinstance(term, (ir.RepeatTerm, ir.CaptureTerm)):
        return _alone(term.body, nullable)
    if isinstance(term, ir.FusedTerm):
        return _alone(term.anchor, nullable)
    return set()


def _self_derivations(grammar: ir.CheckedGrammar, nullable: set[str]) -> list[Diagnostic]:
    edges = {rule.name: sorted(set().union(*(_alone(a.body, nullable) for a in rule.alternatives)))
             for rule in grammar.rules}
    reported: set[str] = set()
    problems = []
    for rule in grammar.rules:
        if rule.name in reported:
            continue
        path = _path_back(rule.name, edges)
        if path is not None:
            reported.update(path)
            chain = " -> ".join(path + [rule.name])
            problems.append(error(f"rule '{rule.name}' can turn into itself without a word in between ({chain});"
                                  " the parse would be endlessly ambiguous", rule.span))
    return problems


def _path_back(start: str, edges: dict[str, list[str]]) -> list[str] | None:
    """A shortest path start -> ... -> start in the graph, as the list of nodes before the return."""
    frontier = [start]
    parents: dict[str, str | None] = {start: None}
    while frontier:
        following = []
        for node in frontier:
            for target in edges.get(node, ()):
                if target == start:
                    path = [node]
                    parent = parents[node]
                    while parent is not None:
                        path.append(parent)
                        parent = parents[parent]
                    return path[::-1]
                if target not in parents:
                    parents[target] = node
                    following.append(target)
        frontier = following
    return None


def _terms(grammar: ir.CheckedGrammar) -> Iterator[ir.Term]:
    for rule in grammar.rules:
        for alternative in rule.alternatives:
            yield from walk(alternative.body)


def _empty_repetitions(grammar: ir.CheckedGrammar, nullable: set[str]) -> list[Diagnostic]:
    return [
        error("this repetition can match an empty stretch, so it could repeat without end; make its body"
              " need a word, gesture or symbol", term.span)
        for term in _terms(grammar)
        if isinstance(term, ir.RepeatTerm) and term.maximum is None and _holds(term.body, nullable, False, False)
    ]


def _fusion_anchors(grammar: ir.CheckedGrammar, nullable: set[str]) -> list[Diagnostic]:
    without_words = _fixpoint(grammar, words=False, events=True)
    problems = []
    for term in _terms(grammar):
        if not isinstance(term, ir.FusedTerm):
            continue
        fusion = grammar.fusions[term.fusion]
        if _holds(term.anchor, nullable, False, False):
            problems.append(error(f"the gesture @{fusion.modality} is fused with something that can be left out,"
                                  " so it may have nothing to be timed against", fusion.span))
        elif fusion.timing is Timing.DURING and _holds(term.anchor, without_words, False, True):
            problems.append(error(f"a 'during' window cannot hold here: the anchor of @{fusion.modality} can be"
                                  " gestures or symbols alone, which are instants with nothing to overlap",
                                  fusion.span))
    return problems


# --- LALR(1) ----------------------------------------------------------------------------------------


def lalr_tables(lowered: LoweredGrammar) -> tuple[list[Diagnostic], LalrTable | None]:
    """Build LALR(1) tables from the lowered grammar once: every conflict explained in COLD's terms,
    and, when there is none, the parse table a generated module embeds."""
    repeated = [
        error(f"two alternatives of {first.description} match exactly the same tokens", first.span) if first == again
        else error(f"{again.description} matches exactly what {first.description} matches", again.span,
                   f"{first.description} is at {first.span}")
        for first, again in lowered.repeated
    ]
    rules = [lark_rule(origin, expansion, alias) for origin, expansion, alias in lowered.productions]
    starts = [lark_name for _, lark_name in lowered.starts]
    try:
        analyser = _Analyser(ParserConf(rules, {}, starts))  # analysis only: no tree callbacks
    except GrammarError as problem:  # the lowering emitted an undefined symbol: our bug, not the author's
        raise RuntimeError(f"coldc lowered a grammar Lark cannot read: {problem}") from problem
    analyser.compute_lr0_states()
    analyser.compute_reads_relations()
    analyser.compute_includes_lookback()
    analyser.compute_lookaheads()
    conflicts = _conflicts(analyser, lowered)
    if repeated or conflicts:
        return repeated + conflicts, None
    return [], _canonical_table(analyser, lowered, rules)


class _Analyser(LALR_Analyzer):
    """Lark's LALR(1) construction, with one step indexed.

    Lark's ``compute_includes_lookback`` (DeRemer and Pennello's `includes` and `lookback`
    relations) scans a state's whole closure for each nonterminal leaving it, which is quadratic where
    one state holds many rules: a start rule with 1000 alternatives took 6 of 8 profiled seconds. The
    relations computed here are the same sets, with each state's items grouped by rule once.
    """

    def compute_includes_lookback(self) -> None:
        items_by_origin: dict[LR0ItemSet, dict[Symbol, list[RulePtr]]] = {}
        for transition in self.nonterminal_transitions:
            state, nonterminal = transition
            if state not in items_by_origin:
                grouped: dict[Symbol, list[RulePtr]] = defaultdict(list)
                for item in state.closure:
                    grouped[item.rule.origin].append(item)
                items_by_origin[state] = grouped
            lookback = self.lookback[transition]
            for item in items_by_origin[state].get(nonterminal, ()):
                expansion = item.rule.expansion
                reached = state
                for position in range(item.index, len(expansion)):
                    step = (reached, expansion[position])
                    reached = reached.transitions[expansion[position]]
                    if step in self.reads and all(s in self.NULLABLE for s in expansion[position + 1:]):
                        self.includes[step].add(transition)
                if item.index == 0:
                    lookback.update((reached, done.rule) for done in reached.closure
                                    if done.is_satisfied and done.rule == item.rule)


def _conflicts(analyser: LALR_Analyzer, lowered: LoweredGrammar) -> list[Diagnostic]:
    def describe(rule) -> LarkRuleOrigin:
        # Lark's own "$root" rules (a start, then the end) can only clash where a rule derives itself
        # without a word, which analyse() reports before building tables.
        return lowered.origin(rule.alias or rule.origin.name)

    def in_order(origins) -> list[LarkRuleOrigin]:
        return sorted(set(origins), key=lambda o: (o.span.path, o.span.line, o.span.col, o.description))

    found: dict[tuple, Diagnostic] = {}
    key: tuple
    for state in analyser.lr0_itemsets:
        for lookahead, reducing in state.lookaheads.items():
            shifts = lookahead in state.transitions
            if not shifts and len(reducing) < 2:
                continue  # one way to go on: no conflict (the common case, so nothing is described)
            token = lowered.describe_terminal(lookahead.name)
            reductions = in_order(describe(rule) for rule in reducing)
            if shifts:
                shifting = in_order(describe(item.rule) for item in state.closure
                                    if not item.is_satisfied and item.next == lookahead)
                left_out = {describe(rule) for rule in reducing if not rule.expansion}
                ends = " or ".join(f"{o.description} {'is left out' if o in left_out else 'ends'}"
                                   for o in reductions)
                goes_on = " or ".join(o.description for o in shifting)
                key = ("shift", token, tuple(reductions), tuple(shifting))
                message = (f"the grammar is not LALR(1) at {token}: the parser cannot tell whether {ends}"
                           f" before it or {goes_on} goes on with it")
                involved = reductions + shifting
            else:
                key = ("reduce", token, tuple(reductions))
                readings = " or as ".join(o.description for o in reductions)
                message = (f"the grammar is not LALR(1) before {token}: the same words can be read as"
                           f" {readings}")
                involved = reductions
            notes = tuple(f"{o.description} is at {o.span}" for o in involved)
            found.setdefault(key, error(message, reductions[0].span, *notes))
    return sorted(found.values(), key=lambda d: (d.span.line, d.span.col, d.message))


def _canonical_table(analyser: LALR_Analyzer, lowered: LoweredGrammar, rules: list[Rule]) -> LalrTable:
    """The conflict-free LALR(1) table with states numbered breadth first from the start states (in
    the lowering's order), each state's actions in symbol-name order. (Lark numbers states in set
    iteration order, which depends on PYTHONHASHSEED.)"""
    roots = {start: analyser.lr0_start_states[start] for _, start in lowered.starts}
    # Lark's "$root" rule of each start (the start rule alone) has a reduce action in the end state
    rules = rules + [item.rule for root in roots.values() for item in root.kernel]
    rule_number = {rule: number for number, rule in enumerate(rules)}
    numbers: dict[LR0ItemSet, int] = {}
    pending: deque[LR0ItemSet] = deque()

    def number(state: LR0ItemSet) -> int:
        if state not in numbers:
            numbers[state] = len(numbers)
            pending.append(state)
        return numbers[state]

    for root in roots.values():
        number(root)
    named_actions: list[list[tuple[str, int, int]]] = []
    while pending:
        state = pending.popleft()
        actions: list[tuple[str, int, LR0ItemSet | Rule]] = [
            (symbol.name, 0, state.transitions[symbol]) for symbol in state.transitions]
        actions += [(lookahead.name, 1, rule) for lookahead, (rule,) in state.lookaheads.items()]  # no conflict
        actions.sort(key=lambda action: action[0])
        named_actions.append([(name, kind, number(target) if isinstance(target, LR0ItemSet) else rule_number[target])
                              for name, kind, target in actions])
    continuations = tuple((numbers[state], found) for state, found in
                          ((state, _continuations(state, rule_number, lowered.joints)) for state in numbers) if found)
    symbols = sorted({name for actions in named_actions for name, _, _ in actions})
    symbol_number = {name: index for index, name in enumerate(symbols)}
    return LalrTable(
        tuple(symbols),
        tuple((rule.origin.name, tuple(symbol.name for symbol in rule.expansion), rule.alias) for rule in rules),
        tuple(tuple(n for name, kind, target in actions for n in (symbol_number[name], kind, target))
              for actions in named_actions),
        tuple((start, numbers[root], numbers[root.transitions[NonTerminal(start)]]) for start, root in roots.items()),
        tuple(sorted(continuations)),
    )


def _continuations(state: LR0ItemSet, rule_number: dict[Rule, int], joints: tuple[tuple[int, ...], ...]
                   ) -> tuple[tuple[str, int], ...]:
    """The terminals that continue a phrase of several words in ``state`` (its kernel items whose dot
    stands between two words of one phrase), each with how many of the phrase's words were said."""
    said: dict[str, int] = {}
    for item in state.kernel:
        number = rule_number[item.rule]
        inside = set(joints[number]) if number < len(joints) else set()
        if item.index not in inside:
            continue
        run = item.index
        while run - 1 in inside:
            run -= 1
        terminal = item.rule.expansion[item.index].name
        said[terminal] = max(said.get(terminal, 0), item.index - run + 1)
    return tuple(sorted(said.items()))
