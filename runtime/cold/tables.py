"""The tables a generated grammar module holds: the only classes its literals construct.

A module that ``coldc build`` writes from a COLD grammar holds only data and the compiled semantic
actions: a :class:`GrammarDescription` (modalities, rules, slots, the fusion and dialog tables, for
tools and for the dialog), :class:`ParserTables` (the Lark grammar text, its LALR(1) parse table —
so that importing a module builds no parser tables — and the shapes that map parse trees back onto
COLD's rules, see :mod:`coldrt.cold.shapes`) and a tuple of action functions. Keeping the tables
apart from the parser and the session lets tools read a grammar without loading either.

How modalities are parsed. COLD promises each modality its own grammar. Events of all modalities are
merged in time order into ONE token stream for ONE Lark LALR(1) parser over all terminals (so the
parser checks how words, gestures and symbols interleave); a modality's grammar is its vocabulary —
the terminals its events produce (:class:`ModalitySpec`), i.e. the projection of the rules onto its
tokens — and the session reports what may come next per modality (``coldrt.cold.session.Expected``).
Fused gestures are not tokens: they are held aside and bound to their anchor's words through the
fusion table when a frame is evaluated.
"""

from __future__ import annotations

from dataclasses import dataclass

from coldrt.cold.vocabulary import Multiplicity, Timing, TokenKind, Turn


@dataclass(frozen=True)
class ModalitySpec:
    """One modality and its vocabulary: which terminal each of its events becomes."""

    name: str
    kind: TokenKind
    values: tuple[str, ...]  # target kinds (gesture) or symbol names (symbols); () for words
    terminals: tuple[tuple[str, str], ...]  # (word, target kind or symbol; its terminal)


@dataclass(frozen=True)
class FusionSpec:
    """A row of the fusion table: bind a gesture of ``modality`` (one of ``kinds``) to an anchor."""

    index: int
    rule: str
    alternative: int
    order: int  # several fusions of one alternative are bound in the order their anchors were said
    modality: str
    kinds: tuple[str, ...]
    timing: Timing
    window: float  # seconds
    variable: str | None


@dataclass(frozen=True)
class DialogSpec:
    """A row of the dialog table. ``template`` parts are texts, or placeholder paths (tuples)."""

    turn: Turn
    rule: str
    slot: str | None
    utterance: tuple[str | tuple[str, ...], ...] | None
    expect: str | None


@dataclass(frozen=True)
class SpeechGrammarSpec:
    """The recogniser's grammar of one words modality, derived by coldc from the COLD rules (a speech
    recogniser can only hear the words its grammar lets it expect; docs/cold.md, "The speech grammar")."""

    modality: str  # the words modality's name ("speech")
    jsgf: str  # JSGF 1.0 text; its public rule is <utterance>
    # (grammar word, ARPAbet phones "M IH L W AH N") for the words the bundled dictionary lacks,
    # resolved at build time from the grammar's spoken forms
    pronunciations: tuple[tuple[str, str], ...]
    # (JSGF rule, location kind "machine"/"location"/"object") whose alternatives a cell's names join
    # at session start (coldrt.speech.cell_names)
    name_rules: tuple[tuple[str, str], ...] = ()
    # the same language as `jsgf`, compiled by coldc into a minimal deterministic automaton, in
    # pocketsphinx's FSG text format (pocketsphinx's own JSGF compiler expands every rule reference in
    # place, which grammars like the examples outgrow)
    fsg: str = ""
    fillers: tuple[str, ...] = ()  # the filler phrases, looped on every state of `fsg` when a session starts


@dataclass(frozen=True)
class RuleInfo:
    name: str
    alternatives: int
    slots: tuple[str, ...]  # the record fields its alternatives compute
    variables: tuple[tuple[str, ...], ...]  # the captured variables of each alternative


@dataclass(frozen=True)
class LexiconInfo:
    name: str
    phrases: tuple[str, ...]


@dataclass(frozen=True)
class GrammarDescription:
    """What a grammar offers, for tools and for the dialog: no parser internals."""

    name: str
    start: str
    entry_rules: tuple[str, ...]  # the start rule, then every rule a dialog turn expects
    modalities: tuple[ModalitySpec, ...]
    rules: tuple[RuleInfo, ...]
    lexicons: tuple[LexiconInfo, ...]
    fusions: tuple[FusionSpec, ...]
    dialog: tuple[DialogSpec, ...]
    digits: bool  # whether a word made of digits can be a token
    fillers: tuple[str, ...] = ()  # phrases skipped where the parser cannot take them (words joined by spaces)
    speech: tuple[SpeechGrammarSpec, ...] = ()  # the recogniser's grammar of each words modality

    def rule(self, name: str) -> RuleInfo:
        return next(rule for rule in self.rules if rule.name == name)

    def modality(self, name: str) -> ModalitySpec:
        return next(modality for modality in self.modalities if modality.name == name)

    def speech_grammar(self, modality: str | None = None) -> SpeechGrammarSpec:
        """The recogniser's grammar of the words modality ``modality`` (None: the first one)."""
        for spec in self.speech:
            if modality is None or spec.modality == modality:
                return spec
        words = [m.name for m in self.modalities if m.kind is TokenKind.WORDS]
        if not words:
            raise NoSpeechGrammar(f"grammar {self.name!r} has no words modality, so nothing it says can be heard;"
                                  " declare one, e.g. 'modality speech : words;'")
        if not self.speech:
            raise NoSpeechGrammar(f"the module of grammar {self.name!r} was built without a recogniser's grammar;"
                                  " build it again with this coldc")
        known = ", ".join(repr(name) for name in words)
        raise NoSpeechGrammar(f"grammar {self.name!r} has no words modality {modality!r} (its words modalities:"
                              f" {known})")


class NoSpeechGrammar(ValueError):
    """A grammar module has no recogniser's grammar for the words modality asked for."""


@dataclass(frozen=True)
class AlternativeSpec:
    label: str  # the Lark tree label of this alternative
    rule: str
    index: int
    shape: tuple  # the body's items (see coldrt.cold.shapes)
    multiplicities: tuple[Multiplicity, ...]  # per variable
    action: int  # index into the module's ACTIONS


@dataclass(frozen=True)
class EntrySpec:
    label: str
    lexicon: str
    index: int
    action: int  # a constant action, evaluated once when the grammar is loaded


@dataclass(frozen=True)
class LalrTable:
    """The LALR(1) parse table that ``coldc`` computed while checking the grammar, so that importing a
    module builds no tables (Lark took seconds for that on large grammars). States are numbered in
    a canonical order (breadth first from the start states, actions by symbol name), so the module's
    bytes never depend on hash order."""

    symbols: tuple[str, ...]  # the terminals and Lark rules that actions are keyed by, sorted
    rules: tuple[tuple[str, tuple[str, ...], str | None], ...]  # (Lark rule, its symbols, tree label or None)
    # per state, its actions as consecutive triples: symbol, 0 shift / 1 reduce, next state / rule
    # (flat, which makes the module's literal a third of the size of a tuple per action)
    states: tuple[tuple[int, ...], ...]
    starts: tuple[tuple[str, int, int], ...]  # (Lark start rule, its start state, its end state)
    # (state, ((terminal, words said), ...)): in that state the terminal would be the next word of a
    # phrase of several words ("this" -> "machine"), after that many of its words; the session never
    # takes it there across a rejected event, so words on either side of a gap never join
    continuations: tuple[tuple[int, tuple[tuple[str, int], ...]], ...] = ()


@dataclass(frozen=True)
class ParserTables:
    lark: tuple[str, ...]  # the Lark grammar's lines (plain BNF over declared terminals)
    starts: tuple[tuple[str, str], ...]  # (COLD rule, Lark rule)
    digits: str | None  # the terminal of digit words
    alternatives: tuple[AlternativeSpec, ...]
    entries: tuple[EntrySpec, ...]
    lalr: LalrTable | None = None  # None in modules written before tables were embedded: built from `lark`


TABLE_TYPES = (ModalitySpec, FusionSpec, DialogSpec, RuleInfo, LexiconInfo, GrammarDescription,
               AlternativeSpec, EntrySpec, LalrTable, ParserTables, SpeechGrammarSpec)
"""The classes a generated module's literals construct."""
