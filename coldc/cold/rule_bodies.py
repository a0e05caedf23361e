"""Checking the bodies of rule alternatives: each item's atom, capture, quantifier and fusion clause
resolved against the declared rules, lexicons and modalities, and the IR terms and fusions they make.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from coldc.cold import ir, nodes
from coldc.cold.expressions import ExpressionChecker
from coldc.cold.suggestions import suggest
from coldc.cold.written_words import WrittenWords
from coldrt.cold.vocabulary import Multiplicity, Timing, TokenKind
from coldrt.diagnostics import Diagnostic, Span, error, warning
from coldrt.limits import MAX_SECONDS

_QUANTIFIERS = {"?": (0, 1), "*": (0, None), "+": (1, None)}


@dataclass
class _AlternativeState:
    """What the checker knows while it reads one rule alternative."""

    rule: str
    index: int
    variables: dict[str, tuple[Multiplicity, Span]] = field(default_factory=dict)
    fusions: list[ir.Fusion] = field(default_factory=list)


@dataclass(frozen=True)
class _Context:
    optional: bool = False
    many: bool = False

    def multiplicity(self) -> Multiplicity:
        if self.many:
            return Multiplicity.LIST
        return Multiplicity.OPTIONAL if self.optional else Multiplicity.ONE


class RuleBodyChecker:
    """Turns each rule's alternatives into IR once every file's declarations are known; it numbers the
    grammar's fusions, so it keeps them."""

    def __init__(self, report: Callable[[Diagnostic], None], reserved: Callable[[nodes.WrittenName, str], bool],
                 words: WrittenWords, expressions: ExpressionChecker, modalities: dict[str, ir.Modality],
                 definitions: dict[str, nodes.RuleDeclaration | nodes.LexiconDeclaration]):
        self.report = report
        self.reserved = reserved
        self.words = words
        self.expressions = expressions
        self.modalities = modalities
        self.definitions = definitions
        self.fusions: list[ir.Fusion] = []

    def rule(self, declaration: nodes.RuleDeclaration) -> ir.Rule:
        alternatives = tuple(self._alternative(declaration.name.text, index, alternative)
                             for index, alternative in enumerate(declaration.alternatives))
        return ir.Rule(declaration.name.text, alternatives, declaration.name.span)

    def _alternative(self, rule: str, index: int, alternative: nodes.RuleAlternative) -> ir.Alternative:
        state = _AlternativeState(rule, index)
        body = self._sequence(alternative.body, _Context(), state)
        scope = {name: multiplicity for name, (multiplicity, _) in state.variables.items()}
        used: set[str] = set()
        if alternative.action is not None:
            action = self.expressions.expression(alternative.action, scope, used)
        else:
            action = self._default_action(alternative)
        for name, (_, span) in state.variables.items():
            if name not in used:
                self.report(warning(f"capture '{name}' is never used in the value of this alternative", span))
        self.fusions.extend(state.fusions)
        return ir.Alternative(body, action, tuple(scope.items()), alternative.span)

    @staticmethod
    def _default_action(alternative: nodes.RuleAlternative) -> ir.Expr:
        items = alternative.body.items
        if len(items) == 1 and items[0].quantifier is None and items[0].fusion is None and \
                isinstance(items[0].atom, (nodes.ReferenceAtom, nodes.GestureAtom)):
            return ir.SoleValue(alternative.span)
        return ir.MatchedWords(alternative.span)

    def _sequence(self, sequence: nodes.Sequence, context: _Context, state: _AlternativeState) -> ir.SequenceTerm:
        return ir.SequenceTerm(tuple(self._item(item, context, state) for item in sequence.items), sequence.span)

    def _item(self, item: nodes.Item, context: _Context, state: _AlternativeState) -> ir.Term:
        inner = context
        if item.quantifier is not None:
            minimum, maximum = _QUANTIFIERS[item.quantifier]
            inner = _Context(context.optional or minimum == 0, context.many or maximum is None)
        term = self._atom(item.atom, inner, state)
        if item.capture is not None:
            self._capture(item.capture, inner, state)
            term = ir.CaptureTerm(item.capture.text, term, item.capture.span)
        if item.quantifier is not None:
            minimum, maximum = _QUANTIFIERS[item.quantifier]
            term = ir.RepeatTerm(term, minimum, maximum, item.span)
        if item.fusion is not None:
            term = ir.FusedTerm(term, self._fusion(item.fusion, context, state), item.span)
        return term

    def _capture(self, name: nodes.WrittenName, context: _Context, state: _AlternativeState) -> None:
        if self.reserved(name, "variable"):
            return
        if name.text in state.variables:
            self.report(error(f"duplicate variable '{name.text}' in this alternative", name.span,
                              f"first captured at {state.variables[name.text][1]}"))
            return
        state.variables[name.text] = (context.multiplicity(), name.span)

    def _atom(self, atom: nodes.Atom, context: _Context, state: _AlternativeState) -> ir.Term:
        if isinstance(atom, nodes.Words):
            words = self.words.split(atom.text, atom.span)
            terms = tuple(ir.WordTerm(word, atom.span) for word in words)
            return terms[0] if len(terms) == 1 else ir.SequenceTerm(terms, atom.span, phrase=True)
        if isinstance(atom, nodes.ReferenceAtom):
            return self._reference(atom)
        if isinstance(atom, nodes.GestureAtom):
            return self._gesture(atom, "a gesture")
        if isinstance(atom, nodes.SymbolToken):
            return self._symbol(atom)
        inner = _Context(context.optional or atom.optional or len(atom.alternatives) > 1, context.many)
        options = tuple(self._sequence(option, inner, state) for option in atom.alternatives)
        term: ir.Term = options[0] if len(options) == 1 else ir.ChoiceTerm(options, atom.span)
        return ir.RepeatTerm(term, 0, 1, atom.span) if atom.optional else term

    def _reference(self, reference: nodes.ReferenceAtom) -> ir.Term:
        name = reference.name.text
        if name == "digits":
            self.words.mark_use(reference.span)
            return ir.DigitsTerm(reference.span)
        definition = self.definitions.get(name)
        if isinstance(definition, nodes.RuleDeclaration):
            return ir.RuleTerm(name, reference.span)
        if isinstance(definition, nodes.LexiconDeclaration):
            return ir.LexiconTerm(name, reference.span)
        if name in self.modalities:
            self.report(error(f"'{name}' is a modality: write @{name} for one of its events", reference.span))
        else:
            self.report(error(f"undefined rule or lexicon '{name}'", reference.span,
                              *suggest(name, list(self.definitions) + ["digits"])))
        return ir.RuleTerm(name, reference.span)

    def _gesture(self, gesture: nodes.GestureAtom, role: str) -> ir.GestureTerm:
        name = gesture.modality.text
        modality = self.modalities.get(name)
        if modality is None:
            self.report(error(f"{role} on undeclared modality '{name}'", gesture.modality.span,
                              *suggest(name, self.modalities)))
            return ir.GestureTerm(name, (), gesture.span)
        if modality.kind is not TokenKind.GESTURE:
            hint = f"; name one of its symbols, e.g. @{name}.{modality.values[0]}" if modality.values else ""
            self.report(error(f"'{name}' is a {modality.kind.value} modality, not a gesture modality{hint}",
                              gesture.modality.span))
            return ir.GestureTerm(name, (), gesture.span)
        for kind in gesture.kinds:
            if kind.text not in modality.values:
                self.report(error(f"modality '{name}' carries no target kind '{kind.text}' (it carries:"
                                  f" {', '.join(modality.values)})", kind.span))
        kinds = tuple(kind.text for kind in gesture.kinds) or modality.values
        return ir.GestureTerm(name, kinds, gesture.span)

    def _symbol(self, token: nodes.SymbolToken) -> ir.SymbolTerm:
        name, symbol = token.modality.text, token.symbol.text
        modality = self.modalities.get(name)
        if modality is None:
            self.report(error(f"undeclared modality '{name}'", token.modality.span, *suggest(name, self.modalities)))
        elif modality.kind is not TokenKind.SYMBOLS:
            self.report(error(f"'{name}' is a {modality.kind.value} modality; only a symbols modality has"
                              " named events", token.modality.span))
        elif symbol not in modality.values:
            self.report(error(f"modality '{name}' has no symbol '{symbol}' (it has: {', '.join(modality.values)})",
                              token.symbol.span))
        return ir.SymbolTerm(name, symbol, token.span)

    def _fusion(self, fusion: nodes.FusionClause, context: _Context, state: _AlternativeState) -> int:
        gesture = self._gesture(fusion.gesture, "fusion")
        window = float(fusion.window) * (0.001 if fusion.unit == "ms" else 1.0)
        if window <= 0:
            self.report(error(f"impossible fusion window {fusion.window}{fusion.unit}: a gesture can only fall"
                              " within a window longer than zero", fusion.span))
        elif not window <= MAX_SECONDS:
            self.report(error(f"this fusion window is longer than the {MAX_SECONDS:g} s a time may be "
                              "(docs/limits.md)", fusion.span))
        if fusion.capture is not None:
            self._capture(fusion.capture, context, state)
        index = len(self.fusions) + len(state.fusions)
        timing = Timing(fusion.timing) if fusion.timing else Timing.EITHER
        state.fusions.append(ir.Fusion(index, state.rule, state.index, len(state.fusions), gesture.modality,
                                       gesture.kinds, timing, window,
                                       fusion.capture.text if fusion.capture else None, fusion.span))
        return index

