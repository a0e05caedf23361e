"""Checked COLD rules -> the speech recogniser's grammar of each words modality (JSGF, and the same
language as a minimal automaton in pocketsphinx's FSG format), with the phones of the words the
pronouncing dictionary lacks.

A grammar-constrained recogniser hears only word sequences its grammar allows, so this grammar is the
words modality's projection of the COLD rules: every path of words the parser can take (gestures and
symbols are other modalities and simply absent; the built-in ``digits`` is written, not spoken: the
number words cover it), the grammar's fillers after any word, and the dialog's own words for correcting
and abandoning (:mod:`coldrt.dialog.repairs`). One JSGF rule stands for each COLD rule and lexicon,
named after it, with a comment naming its file and line; repetitions are JSGF ``*`` and ``+``.

A finite-state grammar has only right recursion: a rule may lead back to itself only through
references at the very end of alternatives. pocketsphinx checks that within one alternative only (and
builds a wrong grammar otherwise); this module checks whole cycles and reports any other recursion as
a build error. Every word is checked to be a plain JSGF token, so no text of the author's reaches the
output unescaped (rule names are COLD identifiers; comments name files through :func:`ascii` unless
plainly a path). :mod:`coldc.codegen.speech_automaton` compiles the rules into the automaton.

docs/cold.md ("The speech grammar") says what the recogniser hears and why.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from coldc.codegen import speech_automaton as fsa
from coldc.codegen.speech_automaton import Alt, Expr, Ref, Repeat, SaidWord, Seq
from coldc.cold import ir
from coldc.cold.lowering import LoweredGrammar
from coldrt.cold.tables import SpeechGrammarSpec
from coldrt.cold.vocabulary import TokenKind, Turn
from coldrt.diagnostics import Diagnostic, Span, error
from coldrt.dialog.repairs import ABANDON_MARKERS, CORRECTION_MARKERS
from coldrt.speech.dictionary import PronouncingDictionary, spoken_name

_TOKEN = re.compile(r"[!-~]+")  # printable ASCII without spaces...
_RESERVED = set('=;|*+<>()[]{}/"\\')  # ...and none of JSGF's own characters
_PLAIN_PATH = re.compile(r"[A-Za-z0-9_.][A-Za-z0-9_./-]*")
# The rules this module writes itself, and names pocketsphinx or JSGF keep (<NULL>, <VOID>, <g00001>...):
# a COLD rule or lexicon of such a name is written with a suffix no COLD name can have.
_OWN_RULES = ("utterance", "confirmation", "said", "turn", "abandon", "correction_marker", "abandon_marker",
              "fillers")
_KEPT = re.compile(r"NULL|VOID|g[0-9]{5}")
NAME_RULE_PREFIX = "named_"
"""A lexicon called ``named_<kind>`` lists names of that gesture target kind (docs/cold.md): a cell's
names of that kind join it when a session starts."""

_VOID, _EMPTY, _WORDS = 0, 1, 2  # what a term can say: nothing at all (it needs digits), only silence, words


@dataclass
class _Reference:
    source: str  # the COLD rule the reference is in
    target: str
    tail: bool
    span: Span


@dataclass
class _Derivation:
    """The words modality's projection of the grammar's rules, as :mod:`speech_automaton` expressions."""

    grammar: ir.CheckedGrammar
    reachable: set[str]
    says: dict[str, int] = field(default_factory=dict)  # rule or lexicon -> _VOID / _EMPTY / _WORDS
    references: list[_Reference] = field(default_factory=list)
    words: dict[str, Span] = field(default_factory=dict)  # word -> its first use
    names: dict[str, str] = field(default_factory=dict)  # rule or lexicon that says words -> its JSGF rule
    settled: dict[int, int] = field(default_factory=dict)  # id(term) -> what it says, once the analysis is done

    def analyse(self) -> None:
        """Which rules can say words, only silence (gestures only), or nothing (only digits), to a fixed point."""
        for lexicon in self.grammar.lexicons:
            if lexicon.name in self.reachable:
                self.says[lexicon.name] = _WORDS
        rules = [rule for rule in self.grammar.rules if rule.name in self.reachable]
        for rule in rules:
            self.says[rule.name] = _VOID
        changed = True
        while changed:
            changed = False
            for rule in reversed(rules):  # rules mostly refer to rules written after them
                said = max((self.term_says(a.body) for a in rule.alternatives), default=_VOID)
                if said > self.says[rule.name]:
                    self.says[rule.name], changed = said, True
        lexicons = {lexicon.name for lexicon in self.grammar.lexicons}
        for name, said in self.says.items():
            if said == _WORDS:
                own = name in _OWN_RULES or _KEPT.fullmatch(name)
                self.names[name] = f"{name}-{'lexicon' if name in lexicons else 'rule'}" if own else name

    def term_says(self, term: ir.Term) -> int:
        if self.names:  # the analysis is done: what a term says no longer changes
            found = self.settled.get(id(term))
            if found is None:
                found = self.settled[id(term)] = self._says(term)
            return found
        return self._says(term)

    def _says(self, term: ir.Term) -> int:
        if isinstance(term, ir.WordTerm):
            return _WORDS
        if isinstance(term, ir.DigitsTerm):
            return _VOID
        if isinstance(term, (ir.GestureTerm, ir.SymbolTerm)):
            return _EMPTY
        if isinstance(term, ir.RuleTerm):
            return self.says[term.rule]
        if isinstance(term, ir.LexiconTerm):
            return self.says[term.lexicon]
        if isinstance(term, ir.SequenceTerm):
            said = [self.term_says(item) for item in term.items]
            return min(said, default=_EMPTY) and max(said, default=_EMPTY)
        if isinstance(term, (ir.CaptureTerm, ir.FusedTerm)):
            return self.term_says(term.body if isinstance(term, ir.CaptureTerm) else term.anchor)
        if isinstance(term, ir.ChoiceTerm):
            return max(self.term_says(option) for option in term.options)
        if isinstance(term, ir.RepeatTerm):
            body = self.term_says(term.body)
            return max(body, _EMPTY) if term.minimum == 0 else body
        raise TypeError(f"no speech for the term {type(term).__name__}")

    def expr(self, term: ir.Term, rule: str, tail: bool) -> Expr | None:
        """The term's words; None for a term that says only silence or cannot be said."""
        if self.term_says(term) != _WORDS:
            return None
        if isinstance(term, ir.WordTerm):
            self.words.setdefault(term.word, term.span)
            return SaidWord(term.word)
        if isinstance(term, (ir.RuleTerm, ir.LexiconTerm)):
            target = term.rule if isinstance(term, ir.RuleTerm) else term.lexicon
            self.references.append(_Reference(rule, target, tail, term.span))
            return Ref(self.names[target], tail)
        if isinstance(term, ir.SequenceTerm):
            saying = [item for item in term.items if self.term_says(item) == _WORDS]
            items = [self.expr(item, rule, tail and item is saying[-1]) for item in saying]
            kept = tuple(item for item in items if item is not None)
            return kept[0] if len(kept) == 1 else Seq(kept)
        if isinstance(term, ir.CaptureTerm):
            return self.expr(term.body, rule, tail)
        if isinstance(term, ir.FusedTerm):
            return self.expr(term.anchor, rule, tail)
        if isinstance(term, ir.ChoiceTerm):
            return self.alternatives(term.options, rule, tail)
        assert isinstance(term, ir.RepeatTerm)
        body = self.expr(term.body, rule, tail and term.maximum == 1)
        assert body is not None
        return Alt((body,), optional=True) if term.maximum == 1 else Repeat(body, term.minimum)

    def alternatives(self, options: Iterable[ir.Term], rule: str, tail: bool) -> Expr | None:
        """The options that say words, each once; optional when one of them says only silence."""
        said = [(option, self.term_says(option)) for option in options]
        optional = any(says == _EMPTY for _, says in said)
        exprs: list[Expr] = []
        for option, _ in said:
            expr = self.expr(option, rule, tail)
            if isinstance(expr, Alt):  # alternatives among alternatives are alternatives
                exprs.extend(expr.options)
                optional = optional or expr.optional
            elif expr is not None:
                exprs.append(expr)
        kept = tuple(dict.fromkeys(exprs))
        if not kept:
            return None
        return kept[0] if len(kept) == 1 and not optional else Alt(kept, optional)


def _phrases(phrases: Iterable[tuple[str, ...]]) -> Alt:
    return Alt(tuple(dict.fromkeys(Seq(tuple(SaidWord(w) for w in words)) if len(words) > 1 else SaidWord(words[0])
                                   for words in phrases)))


def _dialog_rules(turns: list[str], confirmations: list[str]) -> dict[str, Expr]:
    """What one utterance may be: turns the dialog takes, a marker correcting the turn before it
    ("in the lathe no the mill"), an abandon marker and the utterance again; an answer to the
    confirmation may go on with the next command ("yes make three more")."""
    said = Seq((Ref("turn"), Repeat(Seq((Ref("correction_marker"), Ref("turn"))), 0)))
    rules: dict[str, Expr] = {
        "said": said if turns else Alt(()),
        "abandon": Seq((Ref("abandon_marker"), Alt((Ref("utterance"),), True))),
        "correction_marker": _phrases(CORRECTION_MARKERS),
        "abandon_marker": _phrases(ABANDON_MARKERS),
        "turn": Alt(tuple(Ref(name) for name in turns)),
    }
    ending = Alt((Seq((Ref("said"), Alt((Ref("abandon"),), True))), Ref("abandon")))
    if confirmations:
        rules["confirmation"] = Alt(tuple(Ref(name) for name in confirmations))
        rules["utterance"] = Seq((Alt((Ref("confirmation"),), True), ending))
    else:
        rules["utterance"] = ending
    return rules


# --- JSGF text ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Jsgf:
    """An expansion's text and how it binds: an atom, a sequence of atoms, or alternatives."""

    text: str
    kind: str  # "atom" | "sequence" | "choice"

    def atom(self) -> str:
        return self.text if self.kind == "atom" else f"({self.text})"

    def item(self) -> str:
        return f"({self.text})" if self.kind == "choice" else self.text


_AFTER_WORD = " <fillers>"


def _jsgf(expr: Expr) -> _Jsgf:
    """JSGF for an expression, every word followed by the fillers."""
    if isinstance(expr, SaidWord):
        return _Jsgf(f"{expr.word}{_AFTER_WORD}", "sequence")
    if isinstance(expr, Ref):
        return _Jsgf(f"<{expr.rule}>", "atom")
    if isinstance(expr, Seq):
        return _Jsgf(" ".join(_jsgf(item).item() for item in expr.items), "sequence")
    if isinstance(expr, Repeat):
        return _Jsgf(_jsgf(expr.body).atom() + ("+" if expr.minimum else "*"), "atom")
    options = [_jsgf(option).text for option in expr.options] or ["<VOID>"]
    if expr.optional:
        return _Jsgf(f"[{' | '.join(options)}]", "atom")
    if len(options) == 1:
        return _Jsgf(options[0], "sequence")
    if all(option.endswith(_AFTER_WORD) for option in options):  # "(make | put <fillers> it) <fillers>"
        return _Jsgf(f"({' | '.join(option[:-len(_AFTER_WORD)] for option in options)}){_AFTER_WORD}", "sequence")
    return _Jsgf(" | ".join(options), "choice")


def _cycles(rules: Mapping[str, Expr]) -> dict[str, int]:
    """The rules on a cycle of references, numbered by cycle."""
    edges = {name: sorted({ref.rule for ref in fsa.references(expr)}) for name, expr in rules.items()}
    component = fsa.components(edges)
    sizes: dict[int, int] = {}
    for number in component.values():
        sizes[number] = sizes.get(number, 0) + 1
    return {rule: number for rule, number in component.items() if sizes[number] > 1 or rule in edges[rule]}


def _finite_state_errors(derivation: _Derivation, cycles: Mapping[str, int]) -> list[Diagnostic]:
    """References on a cycle of rules with words after them: no finite-state grammar says that."""
    return [error(f"the speech recogniser needs a finite-state grammar, but rule '{r.source}' refers to"
                  + (" itself" if r.source == r.target else f" '{r.target}', which leads back to '{r.source}',")
                  + " here, and words may follow (only a reference at the very end of an alternative may lead"
                  " back); write the repetition with * or +, or move the reference to the end", r.span)
            for r in derivation.references
            if not r.tail and _same_cycle(cycles, derivation.names.get(r.source), derivation.names.get(r.target))]


def _same_cycle(cycles: Mapping[str, int], source: str | None, target: str | None) -> bool:
    return source in cycles and cycles.get(target or "") == cycles[source or ""]


@dataclass
class _Written:
    """The speech grammar of a grammar, before it is checked for recursion and pronunciations."""

    rules: dict[str, Expr]  # own and COLD rules and lexicons
    comments: dict[str, str]  # rule -> the comment above it
    name_rules: tuple[tuple[str, str], ...]
    fillers: tuple[tuple[str, ...], ...]


def _written(derivation: _Derivation, starts: tuple[str, ...], files: Mapping[str, str],
             fillers: tuple[tuple[str, ...], ...]) -> _Written:
    grammar = derivation.grammar
    names = derivation.names
    rules: dict[str, Expr] = {}
    comments: dict[str, str] = {}
    kinds = {kind for m in grammar.modalities if m.kind is TokenKind.GESTURE for kind in m.values}
    name_rules = []

    def place(span: Span) -> str:
        path = files.get(span.path, span.path)
        return f"{path if _PLAIN_PATH.fullmatch(path) else ascii(path)}:{span.line}"
    for rule in grammar.rules:
        if rule.name in names:
            expr = derivation.alternatives([a.body for a in rule.alternatives], rule.name, True)
            assert expr is not None
            rules[names[rule.name]] = expr
            comments[names[rule.name]] = f"rule {rule.name}: {place(rule.span)}"
    for lexicon in grammar.lexicons:
        if lexicon.name not in names:
            continue
        for entry in lexicon.entries:
            for word in entry.words:
                derivation.words.setdefault(word, entry.span)
        rules[names[lexicon.name]] = _phrases(entry.words for entry in lexicon.entries)
        comments[names[lexicon.name]] = f"lexicon {lexicon.name}: {place(lexicon.span)}"
        kind = lexicon.name.removeprefix(NAME_RULE_PREFIX)
        if lexicon.name.startswith(NAME_RULE_PREFIX) and kind in kinds:
            name_rules.append((names[lexicon.name], kind))
            comments[names[lexicon.name]] += f"; a cell's {kind} names join it"
    turns = [names[name] for name in dict.fromkeys(starts) if name in names]
    confirmations = [names[turn.expect] for turn in grammar.dialog
                     if turn.turn is Turn.COMPLETE and turn.expect is not None and turn.expect in names]
    rules.update(_dialog_rules(turns, list(dict.fromkeys(confirmations))))
    return _Written(rules, comments, tuple(name_rules), fillers)


def _jsgf_text(written: _Written, grammar_name: str, modality: str) -> str:
    lines = ["#JSGF V1.0;", "", f"// The speech recogniser's grammar of modality '{modality}' of COLD grammar"
             f" '{grammar_name}',", "// derived by coldc build (docs/cold.md, \"The speech grammar\").",
             f"grammar {grammar_name if re.fullmatch(r'[A-Za-z_][A-Za-z0-9_]*', grammar_name) else 'cold'};", "",
             "// An utterance: turns the dialog takes (the command, or an answer a dialog turn expects), a",
             "// marker correcting the turn before it ('in the lathe no the mill'), or abandoning what was",
             "// said ('cancel'); the answer to the confirmation may go on with the next command ('yes make",
             "// three more'). coldrt.dialog.repairs decides what the words after a marker replace.",
             f"public <utterance> = <fillers> {_jsgf(written.rules['utterance']).item()};"]
    for name in ("confirmation", "said", "turn", "abandon", "correction_marker", "abandon_marker"):
        if name in written.rules:
            lines.append(f"<{name}> = {_jsgf(written.rules[name]).text};")
    fillers = f"({' | '.join(' '.join(phrase) for phrase in written.fillers)})*" if written.fillers else "<NULL>"
    lines += ["", "// the grammar's fillers, skipped wherever the parser cannot take them", f"<fillers> = {fillers};"]
    for name, comment in written.comments.items():
        lines += ["", f"// {comment}", f"<{name}> = {_jsgf(written.rules[name]).text};"]
    return "\n".join(lines) + "\n"


_FILLER_PHONES = {"erm": "ER M"}
"""Words of the runtime's default fillers that the CMU dictionary lacks."""


def speech_grammars(grammar: ir.CheckedGrammar, lowered: LoweredGrammar, files: Mapping[str, str],
                    dictionary: PronouncingDictionary | None = None
                    ) -> tuple[tuple[SpeechGrammarSpec, ...], tuple[Diagnostic, ...]]:
    """The recogniser's grammar of each words modality, and the errors that keep one from being built.

    ``files`` maps each span's path to the file's name in comments (relative to the main file).
    """
    modalities = [m.name for m in grammar.modalities if m.kind is TokenKind.WORDS]
    if not modalities:
        return (), ()
    derivation = _Derivation(grammar, {name for name, _ in lowered.names})
    derivation.analyse()
    dictionary = dictionary or PronouncingDictionary.bundled()
    fillers = tuple(phrase for phrase in grammar.fillers if all(_sayable(word, grammar, dictionary) for word in phrase))
    written = _written(derivation, tuple(rule for rule, _ in lowered.starts), files, fillers)
    cycles = _cycles(written.rules)
    problems = _finite_state_errors(derivation, cycles)
    main = Span(grammar.files[0], 1, 1)
    for phrase in (*fillers, *CORRECTION_MARKERS, *ABANDON_MARKERS):
        for word in phrase:
            derivation.words.setdefault(word, main)
    pronunciations = _pronunciations(derivation.words, grammar.pronunciations, dictionary, problems)
    if problems:
        return (), tuple(problems)
    fsg = fsa.compile_rules(written.rules, cycles, "utterance")
    return tuple(SpeechGrammarSpec(modality, _jsgf_text(written, grammar.name, modality), pronunciations,
                                   written.name_rules, fsg, tuple(" ".join(phrase) for phrase in fillers))
                 for modality in modalities), ()


def _sayable(word: str, grammar: ir.CheckedGrammar, dictionary: PronouncingDictionary) -> bool:
    """Whether a filler's word can be in the speech grammar: a filler the recogniser cannot say or write
    is left out of it (fillers carry nothing; the parser still skips it when typed)."""
    if not _TOKEN.fullmatch(word) or _RESERVED & set(word):
        return False
    return word in dictionary or word in _FILLER_PHONES or any(p.word == word for p in grammar.pronunciations) \
        or dictionary.spoken(spoken_name(word, dictionary) or "") is not None


def _pronunciations(words: Mapping[str, Span], given: tuple[ir.Pronunciation, ...],
                    dictionary: PronouncingDictionary, problems: list[Diagnostic]) -> tuple[tuple[str, str], ...]:
    """(word, phones) for every word the dictionary lacks, from its spoken form (given, or its words and
    numbers: "mill1" is "mill one"); what cannot be pronounced or written is added to ``problems``."""
    spoken = {p.word: p for p in given}
    found = []
    for word in sorted(words):
        span = words[word]
        if not _TOKEN.fullmatch(word) or _RESERVED & set(word):
            problems.append(error(f"the word {word!r} cannot be written in the speech recogniser's grammar: a word"
                                  " there is printable ASCII without spaces or any of = ; | * + < > ( ) [ ] { }"
                                  " / \" \\", span))
        elif word in dictionary:
            continue
        elif word in spoken:
            phones = _given_phones(spoken[word], dictionary, problems)
            if phones is not None:
                found.append((word, phones))
        elif (phones := _FILLER_PHONES.get(word) or dictionary.spoken(spoken_name(word, dictionary) or "")):
            found.append((word, phones))
        else:
            problems.append(error(
                f"the speech recogniser cannot pronounce the word \"{word}\": its dictionary"
                f" ({Path(dictionary.source).name}) lacks it; say how it sounds in dictionary words or in ARPAbet"
                f" phones: 'pronounce \"{word}\" as \"{_guess(word, dictionary)}\";' or"
                f" 'pronounce \"{word}\" as phones \"...\";'", span))
    return tuple(found)


def _guess(word: str, dictionary: PronouncingDictionary) -> str:
    """Two dictionary words the word is made of ("infeed": "in feed"), or a placeholder."""
    for cut in range(len(word) - 2, 1, -1):
        if word[:cut] in dictionary and word[cut:] in dictionary:
            return f"{word[:cut]} {word[cut:]}"
    return "..."


def _given_phones(given: ir.Pronunciation, dictionary: PronouncingDictionary,
                  problems: list[Diagnostic]) -> str | None:
    """The phones of a ``pronounce`` declaration, or None with the problem reported."""
    if given.phones:
        unknown = dictionary.unknown_phones(" ".join(given.spoken))
        if unknown:
            known = " ".join(sorted(dictionary.phone_set))
            problems.append(error(f"the acoustic model has no phone {', '.join(unknown)}; its phones: {known}",
                                  given.span))
            return None
        return " ".join(given.spoken)
    missing = [word for word in given.spoken if word not in dictionary]
    if missing:
        problems.append(error(f"the spoken form of \"{given.word}\" uses {', '.join(repr(w) for w in missing)},"
                              " which the dictionary lacks too: spell it with other words, or give phones"
                              f" ('pronounce \"{given.word}\" as phones \"...\";')", given.span))
        return None
    return dictionary.spoken(" ".join(given.spoken))
