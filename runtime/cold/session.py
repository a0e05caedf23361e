"""The incremental session over one entry rule: feed events, undo, ask what may come next.

Each event becomes a token of the grammar's one LALR(1) parser (gestures that are fused to words are
held aside instead, see :mod:`coldrt.cold.tables`); after every event the session answers with an
:class:`Update`: the status, what may come next per modality (:class:`Expected`) and, when the
command is complete, its frame. :func:`parse` runs a whole command at once.

What people say is not what the grammar spells out, so the session is forgiving where that is safe
and strict where it is not: a filler word the parser cannot take is skipped and named
(``Update.skipped``); an unknown word is rejected with the closest word of the vocabulary; and after a
rejected event, the next word is never taken as the continuation of a phrase of several words begun
before it ("this [not understood] one" is not "this one").
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from enum import Enum

from lark import Token, Tree
from lark.parsers.lalr_interactive_parser import InteractiveParser

from coldrt.cold.compiled import CompiledGrammar
from coldrt.cold.evaluation import Evaluation, EvaluationMemo, GestureBinder, OpenAnchor, Origin
from coldrt.cold.events import Event, Gesture, Press, Word
from coldrt.cold.meaning import Value
from coldrt.cold.vocabulary import TokenKind
from coldrt.limits import MAX_NUMBER_DIGITS, MAX_UTTERANCE_EVENTS

_DIGITS = re.compile(r"[0-9]+(\.[0-9]+)?")


class ParseStatus(str, Enum):
    """Where a session stands after an event."""

    INCOMPLETE = "incomplete"  # more is needed before the command is complete
    COMPLETE = "complete"  # what was said so far is a complete command (more may still follow)
    REJECTED = "rejected"  # this event did not fit; the session is as before it


@dataclass(frozen=True)
class Expected:
    """What may come next, per modality: words, gestures (modality, kind), symbols, a number, the end;
    and ``hints``, the same for people, most useful first: the word that continues the phrase being
    said, then words that go on with the rule being said, then the rest; number words as "a number",
    gestures as "point at a machine", symbols as "@panel.stop"."""

    words: tuple[str, ...] = ()
    gestures: tuple[tuple[str, str], ...] = ()
    symbols: tuple[tuple[str, str], ...] = ()
    digits: bool = False
    end: bool = False
    # a presentation of the fields above, so not compared: two updates expecting the same expect the same
    hints: tuple[str, ...] = field(default=(), compare=False)


NUMBER_HINT = "a number"
"""The hint that stands for digits and for the number words of a lexicon ("one", "twenty")."""


def gesture_hint(kind: str) -> str:
    """A gesture of this target kind, as a hint: "point at a machine", "point at an object"."""
    article = "an" if kind[:1] in "aeiou" else "a"
    return f"point at {article} {kind.replace('_', ' ')}"


def merged(options: Iterable[Expected]) -> Expected:
    """What may come next in any of several readings (answers parsed as several rules at once); the
    hints in the order the readings give them."""
    options = list(options)
    return Expected(tuple(sorted({w for o in options for w in o.words})),
                    tuple(sorted({g for o in options for g in o.gestures})),
                    tuple(sorted({s for o in options for s in o.symbols})),
                    any(o.digits for o in options), any(o.end for o in options),
                    tuple(dict.fromkeys(h for o in options for h in o.hints)))


@dataclass(frozen=True)
class Update:
    """The session's answer to one event."""

    event: Event | None
    status: ParseStatus
    expected: Expected
    frame: Value = None  # the command's meaning when the status is COMPLETE
    partial: tuple[tuple[str, Value], ...] = ()  # (rule, value) of the completed parts so far
    unbound: tuple[Gesture, ...] = ()  # held gestures no anchor has taken (in a complete frame)
    message: str | None = None  # why the event was rejected
    unfilled: tuple[OpenAnchor, ...] = ()  # fused anchors without a gesture (in a complete frame)
    origins: tuple[Origin, ...] = ()  # the alternatives that computed the complete frame, innermost first
    skipped: tuple[str, ...] = ()  # filler words of this event skipped rather than rejected; the parse is as before


@dataclass(frozen=True)
class _UndoStep:
    """What undoing one event restores: the parser (never fed again while kept here), how many
    events and held gestures there were, whether an event had been rejected since the last token
    and the filler words skipped just before."""

    parser: InteractiveParser
    events: int
    held: int
    gap: bool
    filler_run: tuple[str, ...]


class Session:
    """A minimal incremental session over one entry rule: feed events, undo, ask what comes next."""

    def __init__(self, grammar: CompiledGrammar, start: str | None = None):
        self.grammar = grammar
        self._start = grammar.start_rule(start)
        self.reset()

    def reset(self) -> None:
        self._parser = self.grammar.lark.parse_interactive(start=self._start)
        self._events: list[Event] = []
        self._held: list[int] = []  # indices of gestures kept for fusion
        self._history: list[_UndoStep] = []
        self._gap = False  # an event was rejected since the last token: no phrase may continue across it
        self._filler_run: tuple[str, ...] = ()  # the words of a filler phrase skipped just before
        self._memo = EvaluationMemo()
        self._shown: Update | None = None  # the update for the current state, once computed
        self._changed()

    @property
    def events(self) -> tuple[Event, ...]:
        """The events taken, in order: tokens, gestures held for fusion and skipped fillers."""
        return tuple(self._events)

    def feed(self, event: Event) -> Update:
        if len(self._events) >= MAX_UTTERANCE_EVENTS:
            return self._rejected(event, f"one utterance takes at most {MAX_UTTERANCE_EVENTS} words and gestures;"
                                         " end this one (a pause) and say the rest as the next")
        terminals, problem = self._terminals(event)
        if problem is not None:
            return self._rejected(event, problem)
        accepted = next((t for t in terminals if t in self._accepts and self._joins(self._parser, t) is None), None)
        if accepted is not None:
            self._feed_token(event, accepted)
        elif isinstance(event, Gesture):
            self._remember()
            self._held.append(len(self._events))
            self._events.append(event)
            self._changed()
        elif not self._retry_gesture_as_fused(event, terminals):
            if isinstance(event, Word) and self._skips(event.text):
                return self._skip(event)
            return self._rejected(event, self._not_here(event, terminals))
        return self._update(event, None)

    def undo(self) -> Update:
        """Forget the last accepted event (nothing happens when there is none)."""
        if self._history:
            step = self._history.pop()
            self._parser = step.parser
            del self._events[step.events:]
            del self._held[step.held:]
            self._gap, self._filler_run = step.gap, step.filler_run
            self._changed()
        return self.current()

    def current(self) -> Update:
        """The session's state as an update without a new event."""
        return self._update(None, None)

    def _remember(self, parser: InteractiveParser | None = None) -> None:
        """Note what undoing the event about to be taken restores (``parser``: the parser as it was,
        when it is not the one about to be fed, which is copied)."""
        kept = parser if parser is not None else self.grammar.snapshot(self._parser)
        self._history.append(_UndoStep(kept, len(self._events), len(self._held), self._gap, self._filler_run))

    def _feed_token(self, event: Event, terminal: str) -> None:
        self._remember()
        self._shift(event, terminal)

    def _shift(self, event: Event, terminal: str) -> None:
        self._parser.feed_token(Token(terminal, _text(event), start_pos=len(self._events)))
        self._events.append(event)
        self._gap = False
        self._filler_run = ()
        self._changed()

    def _joins(self, parser: InteractiveParser, terminal: str) -> str | None:
        """After a rejected event: the words of the phrase that ``terminal`` would continue across it
        (None: it would not continue one, or nothing was rejected)."""
        if not self._gap:
            return None
        said = self.grammar.continuations.get(parser.parser_state.state_stack[-1], {}).get(terminal)
        if said is None:
            return None
        words: list[str] = []  # the phrase's words so far: the tokens on top of the value stack
        for value in reversed(parser.parser_state.value_stack[-said:]):
            if not isinstance(value, Token):
                break
            words.insert(0, str(value))
        return " ".join(words)

    def _skips(self, word: str) -> bool:
        """Whether ``word``, which the parser cannot take here, is a filler (or goes on with one)."""
        prefixes = self.grammar.filler_prefixes
        return (*self._filler_run, word) in prefixes or (word,) in prefixes

    def _skip(self, event: Word) -> Update:
        """Skip a filler word: kept among the events (undo forgets it), the parse as it was."""
        self._remember()
        run = (*self._filler_run, event.text)
        self._filler_run = run if run in self.grammar.filler_prefixes else (event.text,)
        self._events.append(event)
        return replace(self._update(event, None), skipped=(event.text,))

    def _rejected(self, event: Event, problem: str) -> Update:
        """The update of a rejected event: the parse as it was, with a gap no phrase goes on across."""
        if not self._gap:
            self._gap = True
            self._shown = None  # what may come next changes: no phrase goes on across the gap
        self._filler_run = ()
        return self._update(event, problem)

    def _changed(self) -> None:
        """The parser, the events or the held gestures changed: the next update is computed anew (once
        per state, as a dialog asks for the current update several times per event)."""
        self._accepts = self.grammar.accepts(self._parser)
        self._shown = None

    def _retry_gesture_as_fused(self, event: Event, terminals: list[str]) -> bool:
        """A gesture just fed as a token may belong to the next words' anchor ("@point this
        machine"): if the event fits once that gesture is held for fusion instead, take that reading.
        Undoing the event brings back the gesture as a token."""
        last = len(self._events) - 1
        if last < 0 or not isinstance(self._events[last], Gesture) or last in self._held:
            return False
        without = self.grammar.snapshot(self._history[-1].parser)
        options = self.grammar.accepts(without)
        terminal = next((t for t in terminals if t in options and self._joins(without, t) is None), None)
        if terminal is None:
            return False
        self._remember(self._parser)
        self._parser = without
        self._held.append(last)
        self._shift(event, terminal)
        return True

    def _terminals(self, event: Event) -> tuple[list[str], str | None]:
        """The terminals the event could be, or why it cannot be any."""
        description = self.grammar.description
        if isinstance(event, Word):
            names = [m.name for m in description.modalities if m.kind == TokenKind.WORDS]
            if event.modality is not None and event.modality not in names:
                return [], f"the grammar has no words modality {event.modality!r}"
            if not names:
                return [], "the grammar has no words modality"
            found = [self.grammar.word_terminals[event.text]] if event.text in self.grammar.word_terminals else []
            if self.grammar.tables.digits and _DIGITS.fullmatch(event.text):
                if len(event.text) > MAX_NUMBER_DIGITS:
                    return [], (f"a number of {len(event.text)} digits is longer than any this session takes"
                                f" ({MAX_NUMBER_DIGITS} digits at most)")
                found.append(self.grammar.tables.digits)
            return found, None  # none found: an unknown word, which may still be a filler
        modality = next((m for m in description.modalities if m.name == event.modality), None)
        if modality is None:
            return [], f"the grammar has no modality {event.modality!r}"
        if isinstance(event, Gesture):
            if modality.kind != TokenKind.GESTURE or event.target.kind not in modality.values:
                return [], f"modality {modality.name!r} carries no {event.target.kind!r} gestures"
            terminal = self.grammar.token_of.get((modality.name, event.target.kind))
            return ([terminal] if terminal else []), None
        if modality.kind != TokenKind.SYMBOLS or event.symbol not in modality.values:
            return [], f"modality {modality.name!r} has no symbol {event.symbol!r}"
        terminal = self.grammar.token_of.get((modality.name, event.symbol))
        return ([terminal] if terminal else []), None

    def _not_here(self, event: Word | Press, terminals: list[str]) -> str:
        """Why a word or symbol the session has no place for is rejected."""
        if isinstance(event, Word) and not terminals:
            takeable = {word for word, terminal in self.grammar.word_terminals.items() if terminal in self._accepts}
            close = closest_word(event.text, self.grammar.word_terminals, takeable)
            return f"unknown word {event.text!r}" + (f". Did you mean {close!r}?" if close else "")
        what = f"the word {event.text!r}" if isinstance(event, Word) else f"@{event.modality}.{event.symbol}"
        for terminal in terminals:
            joined = self._joins(self._parser, terminal) if terminal in self._accepts else None
            if joined is not None:
                return f"{what} cannot join {joined!r} across the words not understood in between"
        return f"{what} cannot come here"

    def expected(self) -> Expected:
        grammar = self.grammar
        state = self._parser.parser_state.state_stack[-1]
        continuing = grammar.continuations.get(state, {})
        takeable = self._accepts - set(continuing) if self._gap else self._accepts  # no phrase goes on across a gap
        shifted = grammar.shifts(self._parser)
        words, gestures, symbols = [], [], []
        ranked: dict[str, tuple[int, int]] = {}  # hint -> (rank, kind): what continues the phrase, then the rule
        numbers = takeable & grammar.number_words
        collapse = grammar.tables.digits in takeable  # where a number may come ("five", "5"), not ordinals alone
        for terminal in takeable - {"$END"}:
            rank = 0 if terminal in continuing else 1 if terminal in shifted else 2
            if terminal == grammar.tables.digits:
                hint, kind = NUMBER_HINT, 1
            else:
                owner, value = grammar.terminal_meaning[terminal]
                if not owner:
                    words.append(value)
                    if not (collapse and terminal in numbers):
                        for phrase in grammar.phrases(self._parser, terminal):
                            text = " ".join(grammar.terminal_meaning[t][1] for t in phrase)
                            ranked[text] = min(ranked.get(text, (rank, 0)), (rank, 0))
                        continue
                    hint, kind = (NUMBER_HINT, 1) if collapse and terminal in numbers else (value, 0)
                elif owner in grammar.gesture_modalities:
                    gestures.append((owner, value))
                    hint, kind = gesture_hint(value), 2
                else:
                    symbols.append((owner, value))
                    hint, kind = f"@{owner}.{value}", 3
            ranked[hint] = min(ranked.get(hint, (rank, kind)), (rank, kind))
        hints = tuple(sorted(ranked, key=lambda hint: (*ranked[hint], hint)))
        return Expected(tuple(sorted(words)), tuple(sorted(gestures)), tuple(sorted(symbols)),
                        grammar.tables.digits in takeable, "$END" in takeable, hints)

    def _update(self, event: Event | None, problem: str | None) -> Update:
        """The update for the session's state, computed once per state (see `_changed`); another event
        only changes the event it carries."""
        if self._shown is None:
            self._shown = self._evaluate(event if problem is None else None)
        if problem is not None:
            return Update(event, ParseStatus.REJECTED, self._shown.expected, partial=self._shown.partial,
                          message=problem)
        if self._shown.event is not event:
            self._shown = replace(self._shown, event=event)
        return self._shown

    def _evaluate(self, event: Event | None) -> Update:
        """The update for the session as it is, carrying ``event``."""
        self._memo.next_update()
        expected = self.expected()
        partial = self._partial()
        if not expected.end:
            return Update(event, ParseStatus.INCOMPLETE, expected, partial=partial)
        binder = GestureBinder(self._events, self._held)
        evaluation = Evaluation(self.grammar, self._events, binder, self._memo)
        frame = evaluation.alternative(self.grammar.snapshot(self._parser).feed_eof())
        return Update(event, ParseStatus.COMPLETE, expected, frame, partial, binder.unbound(),
                      unfilled=tuple(binder.unfilled), origins=tuple(evaluation.origins))

    def _partial(self) -> tuple[tuple[str, Value], ...]:
        evaluation = Evaluation(self.grammar, self._events, GestureBinder(self._events, self._held), self._memo)
        return tuple((self.grammar.alternatives[item.data].rule, evaluation.alternative(item))
                     for item in self._parser.parser_state.value_stack
                     if isinstance(item, Tree) and item.data in self.grammar.alternatives)


def closest_word(word: str, vocabulary: Iterable[str], takeable: set[str]) -> str | None:
    """The vocabulary word ``word`` was most likely meant as, when one is close: at most one edit away
    for a word of 3 to 5 letters, two for a longer one (an edit: a letter added, dropped, changed, or
    two neighbours swapped); among those, words the parser could take here first, then the closest,
    then in alphabetical order. None for a word of one or two letters, or when none is close."""
    limit = 0 if len(word) < 3 else 1 if len(word) <= 5 else 2
    scored = [(0 if candidate in takeable else 1, distance, candidate) for candidate in vocabulary
              if abs(len(candidate) - len(word)) <= limit
              and (distance := edit_distance(word, candidate, limit)) <= limit]
    return min(scored)[2] if scored else None


def edit_distance(first: str, second: str, limit: int) -> int:
    """The optimal-string-alignment distance (letters added, dropped, changed, or two neighbours swapped),
    or ``limit + 1`` as soon as it exceeds ``limit``."""
    before: list[int] = []
    previous = list(range(len(second) + 1))
    for i, letter in enumerate(first, 1):
        current = [i] + [0] * len(second)
        for j, other in enumerate(second, 1):
            current[j] = min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (letter != other))
            if i > 1 and j > 1 and letter == second[j - 2] and first[i - 2] == other:
                current[j] = min(current[j], before[j - 2] + 1)
        if min(current) > limit:
            return limit + 1
        before, previous = previous, current
    return previous[-1]


def _text(event: Event) -> str:
    if isinstance(event, Word):
        return event.text
    if isinstance(event, Gesture):
        return event.target.name
    return event.symbol


@dataclass(frozen=True)
class ParseResult:
    """The outcome of a one-shot parse: the frame when complete, and every event that did not fit."""

    complete: bool
    frame: Value
    expected: Expected
    rejected: tuple[tuple[Event, str], ...] = ()
    unbound: tuple[Gesture, ...] = ()
    skipped: tuple[Word, ...] = ()  # the filler words skipped


def parse(grammar: CompiledGrammar, events: Iterable[Event], start: str | None = None) -> ParseResult:
    """Feed all events in time order (stable for equal times) and report the final state."""
    session = Session(grammar, start)
    rejected: list[tuple[Event, str]] = []
    skipped: list[Word] = []
    for event in sorted(events, key=lambda e: e.time):
        update = session.feed(event)
        if update.status is ParseStatus.REJECTED:
            assert update.message is not None, "a rejection says why"
            rejected.append((event, update.message))
        elif update.skipped and isinstance(event, Word):
            skipped.append(event)
    update = session.current()
    return ParseResult(update.status is ParseStatus.COMPLETE, update.frame, update.expected, tuple(rejected),
                       update.unbound, tuple(skipped))
