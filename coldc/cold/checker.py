"""COLD syntax trees -> the checked grammar (:mod:`coldc.cold.ir`) and every diagnostic found on the way.

The checker loads the main file and its imports, resolves every name (modalities, rules, lexicons,
captured variables, library functions, dialog rules and slots), builds the IR, and then hands it to
:mod:`coldc.cold.analysis` for the properties of the grammar as a whole (rules that never finish, empty
loops, fusion anchors, LALR(1) conflicts). It reports problems as diagnostics and never raises on
what an author wrote. The IR is returned only when there is no error.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from coldc.cold import analysis, ir, nodes
from coldc.cold.dialog_turns import DialogChecker
from coldc.cold.expressions import ExpressionChecker
from coldc.cold.loader import SourceLoader
from coldc.cold.lowering import LoweredGrammar
from coldc.cold.rule_bodies import RuleBodyChecker
from coldc.cold.suggestions import suggest
from coldc.cold.written_words import WrittenWords
from coldrt.cold.tables import LalrTable
from coldrt.cold.vocabulary import DEFAULT_FILLERS, TokenKind
from coldrt.collector import collector_paused
from coldrt.diagnostics import Diagnostic, Span, error, sort_key, warning

#: Names that cannot name a rule, lexicon, modality or variable: words COLD itself gives a meaning
#: where a name could also stand, and the built-in word class ``digits``.
RESERVED_NAMES = frozenset({"before", "during", "after", "none", "true", "false", "expect", "digits"})

_DIGIT_WORD = re.compile(r"[0-9]+(\.[0-9]+)?")  # what the built-in `digits` matches


@dataclass(frozen=True)
class GrammarCheck:
    """A checked grammar with what its analysis built, so that ``coldc build`` lowers the grammar and
    builds its LALR(1) tables once, not again after checking."""

    grammar: ir.CheckedGrammar | None  # None when there is an error
    diagnostics: tuple[Diagnostic, ...]  # sorted by position
    lowered: LoweredGrammar | None = None  # None: no grammar, or no start rule
    table: LalrTable | None = None


def check_file(path: str) -> Sequence[Diagnostic]:
    """Every diagnostic for the grammar in ``path`` and the files it imports."""
    return check_grammar(path).diagnostics


def compile_file(path: str) -> tuple[ir.CheckedGrammar | None, tuple[Diagnostic, ...]]:
    """The checked grammar (None when there is an error) and the diagnostics, sorted by position."""
    checked = check_grammar(path)
    return checked.grammar, checked.diagnostics


def check_grammar(path: str) -> GrammarCheck:
    """Load, check and analyse the grammar in ``path`` and the files it imports."""
    with collector_paused():
        return _check_grammar(path)


def _check_grammar(path: str) -> GrammarCheck:
    loader = SourceLoader()
    loader.load(path, Span(path, 1, 1), chain=())
    if loader.failed_main:
        return GrammarCheck(None, tuple(loader.diagnostics))
    checker = _GrammarChecker(loader.files, loader.diagnostics)
    grammar = checker.run()
    diagnostics = tuple(sorted(checker.diagnostics, key=sort_key))
    if any(d.is_error for d in diagnostics):
        return GrammarCheck(None, diagnostics)
    analysed = checker.analysis
    assert analysed is not None, "a grammar without errors has been analysed"
    return GrammarCheck(grammar, diagnostics, analysed.lowered, analysed.table)


def _vocabulary(rules: list[ir.Rule], lexicons: list[ir.Lexicon]) -> set[str]:
    """Every word the rules and lexicons match."""
    words = {word for lexicon in lexicons for entry in lexicon.entries for word in entry.words}
    words.update(term.word for rule in rules for alternative in rule.alternatives
                 for term in analysis.walk(alternative.body) if isinstance(term, ir.WordTerm))
    return words


def _is_reserved(name: nodes.WrittenName, what: str, report: Callable[[Diagnostic], None]) -> bool:
    """Whether ``name`` is one of COLD's reserved words, which then is reported as naming a ``what``."""
    if name.text in RESERVED_NAMES:
        report(error(f"'{name.text}' is reserved in COLD and cannot name a {what}", name.span))
        return True
    return False


class _GrammarChecker:
    """Resolves the declarations of all files and builds the IR, collecting every diagnostic."""

    def __init__(self, files: list[nodes.SourceFile], diagnostics: list[Diagnostic]):
        self.files = files
        self.main = files[0]
        self.diagnostics = diagnostics
        self.modalities: dict[str, ir.Modality] = {}
        self.definitions: dict[str, nodes.RuleDeclaration | nodes.LexiconDeclaration] = {}
        self.analysis: analysis.Analysis | None = None  # made when the grammar has no error
        # the list's own append, not a method of the checker: the collaborators that hold it then make
        # no reference cycle through the checker, which would leave the whole syntax tree to the cyclic
        # collector (0.15 s for 1000 rules) instead of freeing it when the check returns
        self.report: Callable[[Diagnostic], None] = diagnostics.append
        self.expressions = ExpressionChecker(self.report)
        self.words = WrittenWords(self.report)
        self.rule_bodies = RuleBodyChecker(self.report, partial(_is_reserved, report=self.report), self.words,
                                           self.expressions,
                                           self.modalities, self.definitions)

    def run(self) -> ir.CheckedGrammar:
        declarations = [declaration for source in self.files for declaration in source.declarations]
        name = self._grammar_name()
        for declaration in declarations:
            if isinstance(declaration, nodes.ModalityDeclaration):
                self._declare_modality(declaration)
            elif isinstance(declaration, (nodes.RuleDeclaration, nodes.LexiconDeclaration)):
                self._declare(declaration)
        lexicons: list[ir.Lexicon] = []
        rules: list[ir.Rule] = []
        for declaration in declarations:  # in source order, so "first" diagnostics are the first written
            if isinstance(declaration, nodes.LexiconDeclaration) and self._defines(declaration):
                lexicons.append(self._lexicon(declaration))
            elif isinstance(declaration, nodes.RuleDeclaration) and self._defines(declaration):
                rules.append(self.rule_bodies.rule(declaration))
        first_word = self.words.first_use
        if first_word is not None and not any(m.kind is TokenKind.WORDS for m in self.modalities.values()):
            self.report(error("words are used but no modality carries words; declare one, e.g."
                              " 'modality speech : words;'", first_word))
        start = self._start(rules)
        dialog = DialogChecker(self.report).turns(self.files, rules)
        fillers = self._fillers([d for d in declarations if isinstance(d, nodes.FillerDeclaration)], rules, lexicons)
        pronunciations = self._pronunciations(
            [d for d in declarations if isinstance(d, nodes.PronunciationDeclaration)], rules, lexicons, fillers)
        grammar = ir.CheckedGrammar(name, start, tuple(self.modalities.values()), tuple(lexicons), tuple(rules),
                                    tuple(self.rule_bodies.fusions), dialog,
                                    tuple(source.path for source in self.files), fillers, pronunciations)
        if start is not None:
            self._report_unreachable(grammar)
        if not any(d.is_error for d in self.diagnostics):
            self.analysis = analysis.analyse(grammar)
            self.diagnostics.extend(self.analysis.diagnostics)
        return grammar

    # declarations
    def _grammar_name(self) -> str:
        found = [d for d in self.main.declarations if isinstance(d, nodes.GrammarDeclaration)]
        for extra in found[1:]:
            self.report(error("a file has one 'grammar' declaration", extra.span,
                              f"the first is at {found[0].span}"))
        return found[0].name.text if found else Path(self.main.path).stem

    def _defines(self, declaration: nodes.RuleDeclaration | nodes.LexiconDeclaration) -> bool:
        """Whether this declaration is the one its name stands for (not a duplicate)."""
        return self.definitions.get(declaration.name.text) is declaration

    def _declare_modality(self, declaration: nodes.ModalityDeclaration) -> None:
        name = declaration.name.text
        if _is_reserved(declaration.name, "modality", self.report):
            return
        if name in self.modalities:
            self.report(error(f"duplicate modality '{name}'", declaration.name.span,
                              f"first declared at {self.modalities[name].span}"))
            return
        kinds = {kind.value: kind for kind in TokenKind}
        if declaration.kind.text not in kinds:
            self.report(error(f"unknown token kind '{declaration.kind.text}'; a modality carries words,"
                              " gesture(kinds...) or symbols(names...)", declaration.kind.span,
                              *suggest(declaration.kind.text, kinds)))
            return
        kind = kinds[declaration.kind.text]
        values = tuple(value.text for value in declaration.values)
        if kind is TokenKind.WORDS and values:
            self.report(error("a words modality takes no list: write 'words'", declaration.values[0].span))
        if kind is not TokenKind.WORDS and not values:
            what = "target kinds, e.g. gesture(object, location)" if kind is TokenKind.GESTURE else \
                "its symbols, e.g. symbols(start, stop)"
            self.report(error(f"a {kind.value} modality lists {what}", declaration.kind.span))
        for index, value in enumerate(declaration.values):
            if value.text in values[:index]:
                self.report(error(f"'{value.text}' is listed twice", value.span))
        self.modalities[name] = ir.Modality(name, kind, values, declaration.name.span)

    def _declare(self, declaration: nodes.RuleDeclaration | nodes.LexiconDeclaration) -> None:
        what = "rule" if isinstance(declaration, nodes.RuleDeclaration) else "lexicon"
        name = declaration.name.text
        if _is_reserved(declaration.name, what, self.report):
            return
        if name in self.definitions:
            first = self.definitions[name]
            first_what = "rule" if isinstance(first, nodes.RuleDeclaration) else "lexicon"
            self.report(error(f"duplicate {what} '{name}'", declaration.name.span,
                              f"'{name}' is already a {first_what} at {first.name.span}"))
            return
        self.definitions[name] = declaration

    def _start(self, rules: list[ir.Rule]) -> str | None:
        starts = [d for d in self.main.declarations if isinstance(d, nodes.StartDeclaration)]
        for extra in starts[1:]:
            self.report(error("a grammar has one 'start' declaration", extra.span, f"the first is at {starts[0].span}"))
        if starts:
            name = starts[0].rule
            definition = self.definitions.get(name.text)
            if definition is None:
                self.report(error(f"the start rule '{name.text}' is not defined", name.span,
                                  *suggest(name.text, self.definitions)))
                return None
            if not isinstance(definition, nodes.RuleDeclaration):
                self.report(error(f"the start must be a rule; '{name.text}' is a lexicon", name.span))
                return None
            return name.text
        own = [d.name.text for d in self.main.declarations if isinstance(d, nodes.RuleDeclaration)]
        return own[0] if own and own[0] in {rule.name for rule in rules} else None

    def _report_unreachable(self, grammar: ir.CheckedGrammar) -> None:
        reachable = analysis.reachable(grammar)
        for declaration in self.main.declarations:
            if isinstance(declaration, (nodes.RuleDeclaration, nodes.LexiconDeclaration)):
                name = declaration.name.text
                if self._defines(declaration) and name not in reachable:
                    what = "rule" if isinstance(declaration, nodes.RuleDeclaration) else "lexicon"
                    self.report(warning(f"{what} '{name}' is unreachable from the start rule '{grammar.start}'"
                                        " and from every answer a dialog turn expects",
                                        declaration.name.span))

    # fillers
    def _fillers(self, declarations: list[nodes.FillerDeclaration], rules: list[ir.Rule],
                 lexicons: list[ir.Lexicon]) -> tuple[tuple[str, ...], ...]:
        """The filler phrases of all files' declarations: the default list when there is none."""
        if not declarations:
            return tuple(tuple(phrase.split()) for phrase in DEFAULT_FILLERS)
        items = [item for declaration in declarations for item in declaration.items]
        keywords = [item for item in items if isinstance(item, nodes.FillerKeyword)]
        nones = [item for item in keywords if item.word == "none"]
        if nones and len(items) > 1:
            self.report(error("'none' stands alone: 'filler none;' declares that the grammar has no fillers",
                              nones[0].span))
        defaults = [item for item in keywords if item.word == "default"]
        for extra in defaults[1:]:
            self.report(error("'default' is listed twice", extra.span, f"first at {defaults[0].span}"))
        phrases: dict[tuple[str, ...], Span | None] = dict.fromkeys(
            (tuple(phrase.split()) for phrase in DEFAULT_FILLERS), None) if defaults else {}
        vocabulary = _vocabulary(rules, lexicons)
        for item in items:
            if not isinstance(item, nodes.StringLiteral):
                continue
            words = self.words.split(item.value, item.span)
            if not words:
                continue
            if words in phrases:
                first = phrases[words]
                if first is None:
                    self.report(warning(f"the filler \"{item.value}\" is in the default list already", item.span))
                else:
                    self.report(error(f"the filler \"{item.value}\" is listed twice", item.span, f"first at {first}"))
                continue
            phrases[words] = item.span
            if any(_DIGIT_WORD.fullmatch(word) for word in words):
                self.report(error(f"a number is never a filler: \"{item.value}\" would be skipped where it cannot"
                                  " be taken instead of being reported as not understood", item.span))
            used = [word for word in words if word in vocabulary]
            if used:
                self.report(warning(f"the filler \"{item.value}\" uses the grammar's word '{used[0]}': where the"
                                    " parser cannot take it, it is skipped instead of being reported as not"
                                    " understood", item.span))
        return tuple(phrases)

    # spoken forms
    def _pronunciations(self, declarations: list[nodes.PronunciationDeclaration], rules: list[ir.Rule],
                        lexicons: list[ir.Lexicon], fillers: tuple[tuple[str, ...], ...]
                        ) -> tuple[ir.Pronunciation, ...]:
        """The spoken forms of all files' ``pronounce`` declarations, one per word (the phones are checked
        against the acoustic model when the speech grammar is built)."""
        vocabulary = _vocabulary(rules, lexicons) | {word for phrase in fillers for word in phrase}
        found: dict[str, ir.Pronunciation] = {}
        for declaration in declarations:
            word, spoken = declaration.word, declaration.spoken
            said = tuple(spoken.value.split())
            if len(word.value.split()) != 1 or word.value != word.value.strip():
                self.report(error(f"a spoken form is given for one word: \"{word.value}\" is not one word"
                                  " (give each word of a phrase its own)", word.span))
            elif not said:
                self.report(error("an empty spoken form says nothing", spoken.span))
            elif word.value in found:
                self.report(error(f"the word \"{word.value}\" is given a spoken form twice", declaration.span,
                                  f"first at {found[word.value].span}"))
            elif declaration.phones and spoken.value != spoken.value.upper():
                self.report(error("phones are written in upper case, as in the dictionary: write"
                                  f" \"{spoken.value.upper()}\"", spoken.span))
            elif not declaration.phones and spoken.value != spoken.value.lower():
                self.report(error(f"a spoken form is written in lower-case words: write \"{spoken.value.lower()}\""
                                  " (or 'as phones \"...\"' for ARPAbet phones)", spoken.span))
            else:
                found[word.value] = ir.Pronunciation(word.value, said, declaration.phones, declaration.span)
                if word.value not in vocabulary:
                    self.report(warning(f"the word \"{word.value}\" is in no rule, lexicon or filler: its spoken"
                                        " form is never used", word.span))
        return tuple(found.values())

    # lexicons
    def _lexicon(self, declaration: nodes.LexiconDeclaration) -> ir.Lexicon:
        entries: list[ir.LexiconEntry] = []
        seen: dict[tuple[str, ...], Span] = {}
        for entry in declaration.entries:
            value = self.expressions.expression(entry.value, {}, set()) if entry.value is not None else None
            for phrase in entry.phrases:
                words = self.words.split(phrase.value, phrase.span)
                if words in seen:
                    self.report(error(f"the phrase \"{phrase.value}\" is listed twice in lexicon"
                                      f" '{declaration.name.text}'", phrase.span, f"first at {seen[words]}"))
                seen.setdefault(words, phrase.span)
                meaning = value if value is not None else ir.Constant(" ".join(words), phrase.span)
                entries.append(ir.LexiconEntry(words, meaning, phrase.span))
        if not declaration.entries:
            self.report(error(f"lexicon '{declaration.name.text}' has no entries", declaration.name.span))
        return ir.Lexicon(declaration.name.text, tuple(entries), declaration.name.span)
