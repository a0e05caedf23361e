"""The canonical layout of a COLD file: syntax tree -> text.

Formatting is a pure function of the syntax tree, so it is idempotent, and it prints everything the
tree holds — comments included — so parsing its output gives the same tree (spans aside).
Expressions get the fewest parentheses that keep their meaning.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from coldc.cold import nodes
from coldc.cold.parser import parse
from coldrt.diagnostics import Diagnostic, Span, error

_LINE_LIMIT = 100
_PRECEDENCE = {"??": 1, "+": 2, "-": 2, "*": 3, "/": 3}
_UNARY, _POSTFIX = 4, 5
_ONE_LINERS = (nodes.GrammarDeclaration, nodes.ImportDeclaration, nodes.StartDeclaration, nodes.ModalityDeclaration,
               nodes.FillerDeclaration, nodes.PronunciationDeclaration)


def format_source(source: nodes.SourceFile) -> str:
    blocks: list[str] = []
    previous: nodes.Declaration | None = None
    for declaration in source.declarations:
        text = _comments(declaration.comments, "") + _declaration(declaration)
        grouped = (previous is not None and type(previous) is type(declaration)
                   and isinstance(declaration, _ONE_LINERS) and not declaration.comments)
        if blocks and not grouped:
            blocks.append("")
        blocks.append(text)
        previous = declaration
    if source.trailing_comments:
        if blocks:
            blocks.append("")
        blocks.append(_comments(source.trailing_comments, "").rstrip("\n"))
    return "\n".join(blocks) + "\n" if blocks else ""


def _comments(comments: tuple[str, ...], indent: str) -> str:
    return "".join(f"{indent}//{comment}\n" for comment in comments)


def _declaration(declaration: nodes.Declaration) -> str:
    if isinstance(declaration, nodes.GrammarDeclaration):
        return f"grammar {declaration.name.text};"
    if isinstance(declaration, nodes.ImportDeclaration):
        return f"import {quote(declaration.path.value)};"
    if isinstance(declaration, nodes.StartDeclaration):
        return f"start {declaration.rule.text};"
    if isinstance(declaration, nodes.ModalityDeclaration):
        values = f"({', '.join(v.text for v in declaration.values)})" if declaration.values else ""
        return f"modality {declaration.name.text} : {declaration.kind.text}{values};"
    if isinstance(declaration, nodes.LexiconDeclaration):
        entries = [(e.comments, _lexicon_entry(e)) for e in declaration.entries]
        return _block(f"lexicon {declaration.name.text}", entries)
    if isinstance(declaration, nodes.FillerDeclaration):
        items = ", ".join(quote(item.value) if isinstance(item, nodes.StringLiteral) else item.word
                          for item in declaration.items)
        return f"filler {items};"
    if isinstance(declaration, nodes.PronunciationDeclaration):
        spoken = ("phones " if declaration.phones else "") + quote(declaration.spoken.value)
        return f"pronounce {quote(declaration.word.value)} as {spoken};"
    if isinstance(declaration, nodes.DialogDeclaration):
        return _block("dialog", [(e.comments, _dialog_entry(e)) for e in declaration.entries])
    return _rule(declaration)


def _block(head: str, entries: list[tuple[tuple[str, ...], str]]) -> str:
    lines = [f"{head} {{\n"]
    for comments, text in entries:
        lines.append(_comments(comments, "  ") + f"  {text}\n")
    return "".join(lines) + "}"


def _lexicon_entry(entry: nodes.LexiconPhrases) -> str:
    phrases = ", ".join(quote(phrase.value) for phrase in entry.phrases)
    value = f" => {expression(entry.value)}" if entry.value is not None else ""
    return f"{phrases}{value};"


def _dialog_entry(entry: nodes.DialogEntry) -> str:
    target = entry.rule.text + (f".{entry.slot.text}" if entry.slot else "")
    parts = [f"{entry.turn.text} {target} =>"]
    if entry.utterance_kind is not None and entry.utterance is not None:
        parts.append(f"{entry.utterance_kind.text} {quote(entry.utterance.value)}")
    if entry.expect is not None:
        parts.append(f"expect {entry.expect.text}")
    return " ".join(parts) + ";"


def _rule(rule: nodes.RuleDeclaration) -> str:
    alternatives = [_alternative(a) for a in rule.alternatives]
    single = f"rule {rule.name.text} = {alternatives[0]};"
    if len(alternatives) == 1 and not rule.alternatives[0].comments and len(single) <= _LINE_LIMIT:
        return single
    lines = [f"rule {rule.name.text}\n"]
    for index, (alternative, text) in enumerate(zip(rule.alternatives, alternatives)):
        if len(text) + 4 > _LINE_LIMIT:
            text = _broken_alternative(alternative, text)
        lines.append(_comments(alternative.comments, "  ") + f"  {'=' if index == 0 else '|'} {text}\n")
    return "".join(lines) + "  ;"


def _alternative(alternative: nodes.RuleAlternative) -> str:
    action = f" => {expression(alternative.action)}" if alternative.action is not None else ""
    return sequence(alternative.body) + action


def _broken_alternative(alternative: nodes.RuleAlternative, text: str) -> str:
    """An alternative too long for its line, with its record value one field a line (other values
    stay on the line, however long)."""
    record = alternative.action
    if not isinstance(record, nodes.RecordLiteral) or len(record.fields) < 2:
        return text
    fields = ",\n".join(f"      {f.key.text}: {expression(f.value)}" for f in record.fields)
    return f"{sequence(alternative.body)} => {{\n{fields}\n    }}"


def sequence(body: nodes.Sequence) -> str:
    return " ".join(_item(item) for item in body.items)


def _item(item: nodes.Item) -> str:
    text = _atom(item.atom)
    if item.capture is not None:
        text += f":{item.capture.text}"
    if item.quantifier is not None:
        text += item.quantifier
    if item.fusion is not None:
        fusion = item.fusion
        text += f" & {_gesture(fusion.gesture)}"
        if fusion.capture is not None:
            text += f":{fusion.capture.text}"
        text += f" within {fusion.window}{fusion.unit}"
        if fusion.timing is not None:
            text += f" {fusion.timing}"
    return text


def _gesture(gesture: nodes.GestureAtom) -> str:
    kinds = f"<{', '.join(kind.text for kind in gesture.kinds)}>" if gesture.kinds else ""
    return f"@{gesture.modality.text}{kinds}"


def _atom(atom: nodes.Atom) -> str:
    if isinstance(atom, nodes.Words):
        return quote(atom.text)
    if isinstance(atom, nodes.ReferenceAtom):
        return atom.name.text
    if isinstance(atom, nodes.GestureAtom):
        return _gesture(atom)
    if isinstance(atom, nodes.SymbolToken):
        return f"@{atom.modality.text}.{atom.symbol.text}"
    inner = " | ".join(sequence(option) for option in atom.alternatives)
    return f"[{inner}]" if atom.optional else f"({inner})"


def quote(value: str) -> str:
    escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
    return f'"{escaped}"'


def expression(node: nodes.Expression) -> str:
    return _expression(node, 0)


def _expression(node: nodes.Expression, context: int) -> str:
    """`node` as text, parenthesised when it binds more loosely than `context` requires."""
    if isinstance(node, nodes.BinaryOperation):
        level = _PRECEDENCE[node.operator]
        text = f"{_expression(node.left, level)} {node.operator} {_expression(node.right, level + 1)}"
        return f"({text})" if level < context else text
    if isinstance(node, nodes.Negation):
        text = f"-{_expression(node.operand, _UNARY)}"
        return f"({text})" if _UNARY < context else text
    if isinstance(node, nodes.FieldAccess):
        return f"{_expression(node.base, _POSTFIX)}.{node.name.text}"
    if isinstance(node, nodes.NumberLiteral):
        return node.text
    if isinstance(node, nodes.StringLiteral):
        return quote(node.value)
    if isinstance(node, nodes.SymbolLiteral):
        return f"#{node.name}"
    if isinstance(node, nodes.ConstantLiteral):
        return node.word
    if isinstance(node, nodes.Variable):
        return node.name
    if isinstance(node, nodes.RecordLiteral):
        return "{" + ", ".join(f"{f.key.text}: {expression(f.value)}" for f in node.fields) + "}"
    if isinstance(node, nodes.ListLiteral):
        return "[" + ", ".join(expression(item) for item in node.items) + "]"
    arguments = [expression(a) for a in node.arguments]
    arguments += [f"{k.name.text}: {expression(k.value)}" for k in node.keywords]
    return f"{node.function.text}({', '.join(arguments)})"


@dataclass(frozen=True)
class FormattedFile:
    path: str
    original: str
    text: str | None  # None when the file does not parse
    diagnostics: tuple[Diagnostic, ...]

    @property
    def changed(self) -> bool:
        return self.text is not None and self.text != self.original


def format_file(path: str) -> FormattedFile:
    """Read, parse and format one COLD file (its imports are not followed)."""
    try:
        original = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as problem:
        reason = "it is not UTF-8 text" if isinstance(problem, UnicodeDecodeError) else "it cannot be read"
        return FormattedFile(path, "", None, (error(f"cannot read '{path}': {reason}", Span(path, 1, 1)),))
    source, diagnostics = parse(original, path)
    return FormattedFile(path, original, format_source(source) if source else None, diagnostics)
