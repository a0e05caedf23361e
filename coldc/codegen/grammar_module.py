"""Checked COLD grammar -> a generated Python module (``coldc build``) that applications import.

The module holds data and compiled semantic actions only; the logic it needs is in
:mod:`coldrt.cold.tables`, :mod:`coldrt.cold.compiled` (the loaded grammar), :mod:`coldrt.cold.session`,
:mod:`coldrt.cold.library` and :mod:`coldrt.cold.meaning`.

It is built from typed values, never from the author's text. Each semantic action is compiled node
by node from COLD's expression IR into a Python function ``_action_N(m)`` that unpacks the match's
values into locals named after the grammar's captures and returns the action's value. Every other
name in it is the generator's own (``m``, ``_lib``, ``Record``, ``Symbol``, ``field_of``, the
library's functions); a capture's name becomes a local only when it is an ASCII identifier that is
no Python keyword, none of those names and does not start with ``_`` (which the generator keeps for
itself), and gets a spelling of the generator's otherwise (:func:`local_name`); the action calls no
builtin, so no local can shadow one it needs. Every literal goes through the safe literal writer
(:func:`coldc.codegen.python_source.python_literal`, strings through :func:`ascii`); other COLD names
(fields, rules, lexicons) only ever appear inside string literals or as table indices. The comment
above each action names the COLD file and line it comes from: the file by its name in the header
(relative to the main file), written through :func:`ascii` unless it is plainly a path, so that no
file name can end the comment's line.

Builds are deterministic — the header names the sources by their paths relative to the main file,
with their hashes, never absolute paths or times — and skipped when the fingerprint (every source
file's bytes, including imports, and the generator itself) matches the existing module's header.
"""

from __future__ import annotations

import hashlib
import keyword
import os
import re
from collections.abc import Mapping
from importlib import resources
from pathlib import Path

import jinja2

from coldc import __version__
from coldc.codegen import python_source
from coldc.codegen import support as codegen_support
from coldc.codegen.python_source import INDENT, Source
from coldc.codegen.speech_grammar import speech_grammars
from coldc.codegen.support import BuildResult
from coldc.cold import ir
from coldc.cold.checker import check_grammar
from coldc.cold.lowering import LoweredGrammar
from coldrt.cold import shapes as shape_codes
from coldrt.cold import tables as runtime
from coldrt.cold import vocabulary
from coldrt.cold.library import FUNCTIONS, OPERATORS
from coldrt.cold.meaning import Symbol
from coldrt.cold.vocabulary import Multiplicity, Timing, TokenKind, Turn
from coldrt.collector import collector_paused
from coldrt.diagnostics import Diagnostic, DiagnosticError, Span, error

CONSTRUCTORS: dict[type, str] = {**dict.fromkeys(runtime.TABLE_TYPES, "coldrt.cold.tables"),
                                **dict.fromkeys((Multiplicity, Timing, TokenKind, Turn), "coldrt.cold.vocabulary")}
"""The table classes and the vocabulary the module's literals construct."""


def module_name(source: str) -> str:
    """A Python module name for a grammar file: its stem, other characters turned into ``_``."""
    return codegen_support.module_name(source, "grammar_")


# --- semantic actions ---------------------------------------------------------------------------------


ACTION_NAMES = frozenset({"m", "_lib", "Record", "Symbol", "field_of"})
"""The names an action's code refers to (besides its locals); no builtin is among them."""


def local_name(capture: str, position: int) -> str:
    """The Python local holding the alternative's ``position``-th capture, named ``capture`` in COLD.

    The capture's own name when that is an ASCII identifier, not a Python keyword, not one of
    :data:`ACTION_NAMES` and not starting with ``_`` (which the generator keeps for its own names,
    ``_`` for a capture the action does not use); else ``_v_`` and the name (``_v_class``, ``_v_m``)
    when it is an ASCII identifier; else ``_v`` and the position. The three forms never meet, so the
    locals of one alternative are distinct.
    """
    if capture.isascii() and capture.isidentifier():
        if keyword.iskeyword(capture) or capture.startswith("_") or capture in ACTION_NAMES:
            return f"_v_{capture}"
        return capture
    return f"_v{position}"


_PLAIN_PATH = re.compile(r"[A-Za-z0-9_.][A-Za-z0-9_./-]*")  # written as it is in a comment


def _place(path: str, lines: list[int]) -> str:
    """``path:line, line`` for a comment: the path as written when it is plainly a path, else as a
    Python string literal (:func:`ascii`: no newline or other control character ever reaches the line)."""
    shown = path if _PLAIN_PATH.fullmatch(path) else ascii(path)
    return f"{shown}:{', '.join(str(line) for line in lines)}"


class _Actions:
    """Compiles expressions to action functions ``_action_N(m)``, whose locals are the captures (see
    :func:`local_name`); actions whose code is identical are written once, the comment above listing
    every place in the grammar they come from."""

    def __init__(self, files: Mapping[str, str]):
        self._files = files  # a span's path -> the source's name in the header, relative to the main file
        self._bodies: list[str] = []
        self._places: list[dict[str, list[int]]] = []
        self._index: dict[str, int] = {}
        self.uses: set[str] = set()  # which of ACTION_NAMES the actions refer to, besides m

    def add(self, expression: ir.Expr, captures: tuple[str, ...]) -> int:
        """The number of the action computing ``expression`` from the match of ``captures``."""
        action = _ActionCode({name: local_name(name, position) for position, name in enumerate(captures)},
                             self.uses)
        lines = ["return " + python_source.layout(action.code(expression), INDENT, len("return "))]
        if action.read:
            targets = [action.locals[name] if name in action.read else "_" for name in captures]
            lines.insert(0, python_source.layout(python_source.packed("[", targets, "] = m.values"), INDENT))
        body = "".join(f"{INDENT}{line}\n" for line in lines)
        index = self._index.setdefault(body, len(self._bodies))
        if index == len(self._bodies):
            self._bodies.append(body)
            self._places.append({})
        span = expression.span
        if span.path not in self._files:
            raise ValueError(f"an action comes from {span.path!r}, which is not among the grammar's files")
        lines_of_file = self._places[index].setdefault(self._files[span.path], [])
        if span.line not in lines_of_file:
            lines_of_file.append(span.line)
        return index

    def functions(self) -> list[str]:
        """Each action's function, with the comment saying where it comes from."""
        return [_comment("; ".join(_place(path, lines) for path, lines in places.items()))
                + f"def _action_{index}(m):\n{body}"
                for index, (body, places) in enumerate(zip(self._bodies, self._places))]

    def names(self) -> str:
        """The ``ACTIONS`` tuple's source."""
        names = [f"_action_{index}" for index in range(len(self._bodies))]
        return python_source.layout(python_source.packed("(", names, ")", single="," if len(names) == 1 else ""))


def _comment(text: str) -> str:
    """``text`` (one line, no control characters) as comment lines, broken at its spaces to fit."""
    lines, line = [], "#"
    for word in text.split(" "):
        if line != "#" and len(line) + 1 + len(word) > python_source.LINE_WIDTH:
            lines.append(line + "\n")
            line = "#  "
        line += " " + word
    return "".join(lines) + line + "\n"


class _ActionCode:
    """One action's expression as Python source, still to lay out; it remembers the captures the
    expression reads and adds the generator's names it refers to to ``uses``."""

    def __init__(self, locals_: Mapping[str, str], uses: set[str]):
        self.locals = locals_  # capture -> its local
        self.uses = uses
        self.read: set[str] = set()

    def code(self, node: ir.Expr) -> Source:
        code, literal = self.code, python_source.literal_source
        if isinstance(node, ir.Constant):
            if isinstance(node.value, Symbol):
                self.uses.add("Symbol")
                return _call("Symbol(", [literal(node.value.name)])
            return literal(node.value)
        if isinstance(node, ir.VariableRef):
            self.read.add(node.name)
            return self.locals[node.name]
        if isinstance(node, ir.FieldOf):
            self.uses.add("field_of")
            return _call("field_of(", [code(node.base), literal(node.name)])
        if isinstance(node, ir.RecordOf):
            self.uses.add("Record")
            pairs = [(_call("(", [literal(key), code(value)]),) for key, value in node.fields]
            return python_source.group("Record((", pairs, "))", single="," if len(pairs) == 1 else "")
        if isinstance(node, ir.ListOf):
            return python_source.group("(", ((code(item),) for item in node.items), ")",
                                       single="," if len(node.items) == 1 else "")
        if isinstance(node, (ir.LibraryCall, ir.Arithmetic, ir.Negate)):
            self.uses.add("_lib")
        if isinstance(node, ir.LibraryCall):
            signature = FUNCTIONS[node.function]
            names = [signature.name, *(key for key, _ in node.keywords)]
            if any(not name.isidentifier() or keyword.iskeyword(name) for name in names) or \
                    any(key not in signature.keywords for key, _ in node.keywords):
                raise ValueError(f"call of {node.function!r} does not match the library table")
            arguments: list[tuple[Source, ...]] = [(code(argument),) for argument in node.arguments]
            arguments += [(f"{key}=", code(value)) for key, value in node.keywords]
            return python_source.group(f"_lib.{signature.name}(", arguments, ")")
        if isinstance(node, ir.Arithmetic):
            return _call(f"_lib.{OPERATORS[node.operator]}(", [code(node.left), code(node.right)])
        if isinstance(node, ir.Negate):
            return _call("_lib.negate(", [code(node.operand)])
        if isinstance(node, ir.SoleValue):
            return "m.sole"
        if isinstance(node, ir.MatchedWords):
            return "m.words"
        raise TypeError(f"no code for the expression {type(node).__name__}")


def _call(opening: str, arguments: list[Source]) -> Source:
    return python_source.group(opening, ((argument,) for argument in arguments), ")")


# --- parse-tree shapes --------------------------------------------------------------------------------


class _Shapes:
    """The shape of each alternative's body (see :mod:`coldrt.cold.shapes`), naming the helper rules the
    lowering made, which it lists per alternative in the order it lowered the terms (inner first)."""

    def __init__(self, grammar: ir.CheckedGrammar, lowered: LoweredGrammar):
        self.grammar = grammar
        self.words = dict(lowered.words)
        self.gestures = {(modality, kind): terminal for modality, kind, terminal in lowered.gestures}
        self.symbols = {(modality, symbol): terminal for modality, symbol, terminal in lowered.symbols}
        self.digits = lowered.digits

    def body(self, alternative: ir.Alternative, helpers: tuple[str, ...]) -> tuple:
        trail = iter(helpers)
        variables = {name: index for index, (name, _) in enumerate(alternative.variables)}
        shape = self._items(alternative.body, variables, trail)
        if next(trail, None) is not None:
            raise ValueError("the lowering's helper rules do not match the alternative's terms")
        return shape

    def _items(self, term: ir.Term, variables: dict[str, int], trail) -> tuple:
        if isinstance(term, ir.SequenceTerm):
            return tuple(self._shape(item, variables, trail) for item in term.items)
        return (self._shape(term, variables, trail),)

    def _shape(self, term: ir.Term, variables: dict[str, int], trail) -> tuple:
        if isinstance(term, ir.WordTerm):
            return (shape_codes.TOKEN, self.words[term.word])
        if isinstance(term, ir.DigitsTerm):
            return (shape_codes.TOKEN, self.digits)
        if isinstance(term, ir.GestureTerm):
            if len(term.kinds) == 1:
                return (shape_codes.TOKEN, self.gestures[(term.modality, term.kinds[0])])
            return (shape_codes.GESTURE_KINDS, next(trail))
        if isinstance(term, ir.SymbolTerm):
            return (shape_codes.TOKEN, self.symbols[(term.modality, term.symbol)])
        if isinstance(term, ir.RuleTerm):
            return (shape_codes.RULE, term.rule)
        if isinstance(term, ir.LexiconTerm):
            return (shape_codes.LEXICON, term.lexicon)
        if isinstance(term, ir.SequenceTerm):
            return (shape_codes.SEQUENCE, self._items(term, variables, trail))
        if isinstance(term, ir.CaptureTerm):
            return (shape_codes.CAPTURE, variables[term.variable], self._shape(term.body, variables, trail))
        if isinstance(term, ir.ChoiceTerm):
            options = tuple(self._items(option, variables, trail) for option in term.options)
            return (shape_codes.GROUP, next(trail), options)
        if isinstance(term, ir.RepeatTerm):
            body = self._shape(term.body, variables, trail)
            if term.maximum == 1:
                return (shape_codes.OPTIONAL, next(trail), body)
            return (shape_codes.REPETITION, next(trail), body, term.minimum)
        if isinstance(term, ir.FusedTerm):
            anchor = self._shape(term.anchor, variables, trail)
            fusion = self.grammar.fusions[term.fusion]
            variable = variables[fusion.variable] if fusion.variable is not None else -1
            return (shape_codes.FUSED, next(trail), term.fusion, variable, anchor)
        raise TypeError(f"no shape for the term {type(term).__name__}")


# --- the module -----------------------------------------------------------------------------------------


def _description(grammar: ir.CheckedGrammar, lowered: LoweredGrammar,
                 speech: tuple[runtime.SpeechGrammarSpec, ...]) -> runtime.GrammarDescription:
    lowered_names = dict(lowered.names)
    modalities = []
    for modality in grammar.modalities:
        if modality.kind is TokenKind.WORDS:
            terminals = lowered.words
        else:
            table = lowered.gestures if modality.kind is TokenKind.GESTURE else lowered.symbols
            terminals = tuple((value, terminal) for owner, value, terminal in table if owner == modality.name)
        modalities.append(runtime.ModalitySpec(modality.name, modality.kind, modality.values, terminals))
    return runtime.GrammarDescription(
        name=grammar.name,
        start=lowered.starts[0][0],
        entry_rules=tuple(rule for rule, _ in lowered.starts),
        modalities=tuple(modalities),
        rules=tuple(runtime.RuleInfo(rule.name, len(rule.alternatives), rule.slots(),
                                     tuple(tuple(name for name, _ in a.variables) for a in rule.alternatives))
                    for rule in grammar.rules if rule.name in lowered_names),
        lexicons=tuple(runtime.LexiconInfo(lexicon.name, tuple(" ".join(e.words) for e in lexicon.entries))
                       for lexicon in grammar.lexicons if lexicon.name in lowered_names),
        fusions=tuple(runtime.FusionSpec(f.index, f.rule, f.alternative, f.order, f.modality, f.kinds,
                                         f.timing, f.window, f.variable) for f in grammar.fusions),
        dialog=tuple(runtime.DialogSpec(
            turn.turn, turn.rule, turn.slot,
            None if turn.utterance is None else tuple(
                part if isinstance(part, str) else part.path for part in turn.utterance.parts),
            turn.expect) for turn in grammar.dialog),
        digits=lowered.digits is not None,
        fillers=tuple(" ".join(words) for words in grammar.fillers),
        speech=speech,
    )


def _tables(grammar: ir.CheckedGrammar, lowered: LoweredGrammar, table: runtime.LalrTable,
            actions: _Actions) -> runtime.ParserTables:
    shapes = _Shapes(grammar, lowered)
    helpers = dict(lowered.helpers)
    rules = {rule.name: rule for rule in grammar.rules}
    lexicons = {lexicon.name: lexicon for lexicon in grammar.lexicons}
    alternatives = []
    for label, rule_name, index in lowered.alternatives:
        alternative = rules[rule_name].alternatives[index]
        alternatives.append(runtime.AlternativeSpec(
            label, rule_name, index, shapes.body(alternative, helpers[label]),
            tuple(multiplicity for _, multiplicity in alternative.variables),
            actions.add(alternative.action, tuple(name for name, _ in alternative.variables))))
    entries = tuple(
        runtime.EntrySpec(label, lexicon, index, actions.add(lexicons[lexicon].entries[index].value, ()))
        for label, lexicon, index in lowered.entries)
    return runtime.ParserTables(tuple(lowered.text.splitlines()), lowered.starts, lowered.digits,
                                tuple(alternatives), entries, table)


def _template_text() -> str:
    return (resources.files("coldc.codegen.templates") / "grammar.py.j2").read_text(encoding="utf-8")


def _generator_digest() -> bytes:
    """The compiler's files, the template and the runtime modules whose names the literals spell out
    (table classes, vocabulary enums, shape codes) decide the module's bytes besides the sources."""
    spelled_out = [Path(module.__file__) for module in (runtime, vocabulary, shape_codes) if module.__file__]
    return codegen_support.generator_digest(codegen_support.compiler_files() + spelled_out, _template_text())


def render_grammar_module(grammar: ir.CheckedGrammar, lowered: LoweredGrammar, table: runtime.LalrTable,
                          sources: tuple[tuple[str, bytes], ...],
                          speech: tuple[runtime.SpeechGrammarSpec, ...] = ()) -> str:
    """The module's text; ``sources`` are (name relative to the main file, bytes), the main file first;
    ``lowered`` and ``table`` are what the checker's analysis built for ``grammar``."""
    actions = _Actions(dict(zip(grammar.files, (name for name, _ in sources))))
    tables = _tables(grammar, lowered, table, actions)
    literal = lambda value: python_source.python_literal(value, "", CONSTRUCTORS)  # noqa: E731
    environment = jinja2.Environment(autoescape=False, keep_trailing_newline=True,
                                     undefined=jinja2.StrictUndefined)
    return environment.from_string(_template_text()).render(
        version=__version__,
        source_header=python_source.one_line_literal(sources[0][0]),
        source_literal=literal(sources[0][0]),
        fingerprint=codegen_support.fingerprint(sources, _generator_digest()),
        sources_literal=python_source.one_line_literal(tuple(name for name, _ in sources)),
        hashes_literal=literal(tuple((name, hashlib.sha256(data).hexdigest()) for name, data in sources)),
        imports=_imports(actions.uses),
        uses_library="_lib" in actions.uses,
        actions=actions.functions(),
        action_names=actions.names(),
        description_literal=literal(_description(grammar, lowered, speech)),
        tables_literal=literal(tables),
    )


def _imports(uses: set[str]) -> list[str]:
    """The module's imports of classes: those its actions use and those its literals construct."""
    meaning = [("coldrt.cold.meaning", name) for name in uses if name != "_lib"]
    return python_source.import_lines([*((module, cls.__name__) for cls, module in CONSTRUCTORS.items()), *meaning])


def _relative(path: str, main_dir: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), main_dir)).as_posix()


def _read_sources(names: tuple[str, ...], main_dir: Path) -> tuple[tuple[str, bytes], ...] | None:
    try:
        return tuple((name, (main_dir / name).read_bytes()) for name in names)
    except OSError:
        return None


def _up_to_date(target: Path, main_dir: Path, main_name: str) -> bool:
    """Whether the module was built from the main file ``main_name`` and its recorded sources still have
    the bytes its fingerprint was made from."""
    head = codegen_support.read_header(target)
    names = codegen_support.header_literal(head, "sources") if head else None
    if not isinstance(names, tuple) or not names or not all(isinstance(name, str) for name in names):
        return False
    if names[0] != main_name:  # another grammar's module of the same name (a-b.cold, a_b.cold)
        return False
    sources = _read_sources(names, main_dir)
    return sources is not None and \
        codegen_support.existing_fingerprint(target) == codegen_support.fingerprint(sources, _generator_digest())


def build_grammar(source: str, out_dir: str, force: bool = False) -> BuildResult:
    """Write ``out_dir/<module_name(source)>.py`` for the COLD grammar ``source``, unless up to date.

    Raises DiagnosticError for a grammar with errors (or without a start rule), and, unless ``force``,
    for a target that is not this grammar's module (see `codegen_support.check_replaceable`); the
    warnings of a built grammar come back in the result.
    """
    main_dir = Path(source).resolve().parent
    target = Path(out_dir) / f"{module_name(source)}.py"
    if not force:
        codegen_support.check_replaceable(target, source)
    if _up_to_date(target, main_dir, Path(source).name):
        return BuildResult(target, written=False)
    with collector_paused():  # over checking and rendering both: resuming in between cost a full collection
        text, diagnostics, speech = _module_text(source, main_dir)
    try:
        codegen_support.write_atomically(target, text)
        for spec in speech:  # the recogniser's grammar beside the module, for people and other tools
            codegen_support.write_atomically(target.with_name(f"{target.stem}.{spec.modality}.jsgf"), spec.jsgf)
    except OSError as exc:
        raise DiagnosticError([error(f"cannot write the module: {exc.strerror}", Span(str(target), 1, 1))]) from None
    return BuildResult(target, written=True, warnings=tuple(diagnostics))


def _module_text(source: str, main_dir: Path
                 ) -> tuple[str, tuple[Diagnostic, ...], tuple[runtime.SpeechGrammarSpec, ...]]:
    """The module's text for a grammar without errors, the grammar's warnings, and its speech grammars."""
    checked = check_grammar(source)
    grammar, diagnostics = checked.grammar, checked.diagnostics
    if grammar is None:
        raise DiagnosticError(diagnostics)
    if grammar.start is None:
        raise DiagnosticError([*diagnostics, error(
            "this grammar has no rule to start from, so there is no command to parse; build the grammar"
            " that imports it", Span(source, 1, 1))])
    # the analysis lowers and builds tables for every grammar with a start rule and no error
    assert checked.lowered is not None and checked.table is not None
    sources = _read_sources(tuple(_relative(path, main_dir) for path in grammar.files), main_dir)
    if sources is None:
        raise DiagnosticError([error("a source file changed or vanished while it was being built",
                                     Span(source, 1, 1))])
    speech, problems = speech_grammars(grammar, checked.lowered, dict(zip(grammar.files, (n for n, _ in sources))))
    if problems:
        raise DiagnosticError([*diagnostics, *problems])
    return render_grammar_module(grammar, checked.lowered, checked.table, sources, speech), diagnostics, speech
