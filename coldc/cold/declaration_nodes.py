"""Tree -> nodes for COLD's declarations: the file, grammar, import, start, modality, lexicon and rule
declarations, and the dialog table, filler list and spoken forms."""

from __future__ import annotations

from lark import Token

from coldc.cold import nodes
from coldc.cold.node_builder import NodeBuilder


class DeclarationNodes(NodeBuilder):
    """The file and the declarations that name its modalities, lexicons and rules."""

    def start(self, extent, children):
        return nodes.SourceFile(tuple(children), self.path)

    def grammar_decl(self, extent, children):
        return nodes.GrammarDeclaration(self._name(children[0]), self._span(extent))

    def import_decl(self, extent, children):
        return nodes.ImportDeclaration(self._string(children[0]), self._span(extent))

    def start_decl(self, extent, children):
        return nodes.StartDeclaration(self._name(children[0]), self._span(extent))

    def modality_decl(self, extent, children):
        name, kind, values = children
        return nodes.ModalityDeclaration(self._name(name), self._name(kind), values, self._span(extent))

    def modality_values(self, extent, children):
        return tuple(self._name(child) for child in children)

    gesture_kinds = modality_values

    def lexicon_decl(self, extent, children):
        return nodes.LexiconDeclaration(self._name(children[0]), tuple(children[1:]), self._span(extent))

    def lexicon_entry(self, extent, children):
        phrases = tuple(self._string(child) for child in children if isinstance(child, Token))
        values = [child for child in children if not isinstance(child, Token)]
        return nodes.LexiconPhrases(phrases, values[0] if values else None, self._span(extent))

    def rule_decl(self, extent, children):
        return nodes.RuleDeclaration(self._name(children[0]), tuple(children[1:]), self._span(extent))

    def rule_alternative(self, extent, children):
        action = children[1] if len(children) > 1 else None
        return nodes.RuleAlternative(children[0], action, self._span(extent))


class DialogNodes(NodeBuilder):
    """The dialog table's entries, the filler list and the spoken forms, which shape the conversation
    rather than the parse."""

    def dialog_decl(self, extent, children):
        return nodes.DialogDeclaration(tuple(children), self._span(extent))

    def dialog_entry(self, extent, children):
        turn, rule, slot, (utterance_kind, utterance), expect = children
        return nodes.DialogEntry(self._name(turn), self._name(rule), slot, utterance_kind, utterance, expect,
                                 self._span(extent))

    def filler_decl(self, extent, children):
        return nodes.FillerDeclaration(tuple(children), self._span(extent))

    def filler_phrase(self, extent, children):
        return self._string(children[0])

    def filler_default(self, extent, children):
        return nodes.FillerKeyword("default", self._span(extent))

    def filler_none(self, extent, children):
        return nodes.FillerKeyword("none", self._span(extent))

    def pronounce_decl(self, extent, children):
        word, (spoken, phones) = children
        return nodes.PronunciationDeclaration(self._string(word), spoken, phones, self._span(extent))

    def spoken_words(self, extent, children):
        return (self._string(children[0]), False)

    def spoken_phones(self, extent, children):
        return (self._string(children[0]), True)

    def _optional_name(self, extent, children):
        return self._name(children[0]) if children else None

    dialog_slot = expectation = _optional_name

    def utterance(self, extent, children):
        if not children:
            return (None, None)
        return (self._name(children[0]), self._string(children[1]))
