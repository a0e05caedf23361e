"""RAPID text → the syntax tree of :mod:`coldrt.rapid.syntax_tree`, with Lark and the grammar in rapid.lark.

The lexer refuses reserved words outside the subset and over-long names as it meets them, the
transformer refuses the few constructs the grammar accepts but the subset leaves out, and syntax
errors are put into words by :mod:`coldrt.rapid.syntax_errors`; each problem becomes one diagnostic
at its ``file:line:col``. Module-wide rules are :mod:`coldrt.rapid.module_checks`' business.
"""

from __future__ import annotations

import functools
import re
from dataclasses import replace
from importlib import resources
from typing import TypedDict

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedInput, VisitError
from lark.tree import Meta

from coldrt.diagnostics import DiagnosticError, Span, error
from coldrt.limits import MAX_NESTING, MAX_NUMBER_DIGITS, MAX_OPERATORS, RAPID_NUM_MAX
from coldrt.rapid.names import IDENTIFIER_LIMIT, RESERVED_WORDS, STRING_LIMIT
from coldrt.rapid.subset import UNSUPPORTED, UNSUPPORTED_WORDS
from coldrt.rapid.syntax_errors import describe_syntax_error, token_start
from coldrt.rapid.syntax_tree import (
    Aggregate,
    Argument,
    Assignment,
    Binary,
    Bool,
    Branch,
    Case,
    Comment,
    Component,
    DataDeclaration,
    ErrorHandler,
    Expr,
    For,
    Identifier,
    If,
    Index,
    Module,
    Number,
    Procedure,
    ProcedureCall,
    ProcedureParameter,
    Raise,
    RapidFunctionCall,
    Retry,
    Return,
    Statement,
    String,
    Test,
    TryNext,
    Unary,
    While,
    literal_value,
)


class _Refusal(Exception):
    """Raised from inside the lexer or transformer; becomes one diagnostic."""

    def __init__(self, message: str, line: int, col: int):
        super().__init__(message)
        self.message, self.line, self.col = message, line, col


def _check_name(token: Token) -> Token:
    """Lexer callback for identifiers: reserved words outside the subset and over-long names."""
    word = token.value.upper()
    if word in RESERVED_WORDS:
        raise _Refusal(UNSUPPORTED + UNSUPPORTED_WORDS.get(word, word), *token_start(token))
    if len(token.value) > IDENTIFIER_LIMIT:
        raise _Refusal(
            f"identifier {token.value[:IDENTIFIER_LIMIT]}… is longer than RAPID's {IDENTIFIER_LIMIT} characters",
            *token_start(token),
        )
    return token


@functools.cache
def lark_parser() -> Lark:
    """The LALR parser of rapid.lark, built once."""
    grammar = resources.files(__package__).joinpath("rapid.lark").read_text(encoding="utf-8")
    return Lark(
        grammar,
        parser="lalr",
        lexer="basic",
        propagate_positions=True,
        maybe_placeholders=False,
        lexer_callbacks={"NAME": _check_name},
    )


_CHARACTER_CODE = re.compile(r'""|\\\\|\\[0-9A-Fa-f]{2}|\\')


def _decode_string(token: Token) -> str:
    """The value of a RAPID string literal token; a lone ``\\`` is reported at its column."""
    line, col = token_start(token)
    body = token.value[1:-1]
    characters, position = [], 0
    for match in _CHARACTER_CODE.finditer(body):
        characters.append(body[position : match.start()])
        code = match.group()
        if code == "\\":
            raise _Refusal(
                "a \\ in a string starts a character code: two hex digits (\\07) or \\\\ for a backslash",
                line,
                col + 1 + match.start(),
            )
        characters.append('"' if code == '""' else "\\" if code == "\\\\" else chr(int(code[1:], 16)))
        position = match.end()
    characters.append(body[position:])
    value = "".join(characters)
    if len(value) > STRING_LIMIT:
        raise _Refusal(f"string of {len(value)} characters; RAPID strings hold at most {STRING_LIMIT}", line, col)
    return value


def _number(token: Token) -> int | float:
    """A number literal's value; one RAPID's ``num`` cannot hold is refused at its column."""
    text = token.value
    digits = sum(character.isdigit() for character in text)
    if digits > MAX_NUMBER_DIGITS:
        raise _Refusal(f"a number of {digits} digits; at most {MAX_NUMBER_DIGITS} are read", *token_start(token))
    value = float(text)
    if not abs(value) <= RAPID_NUM_MAX:
        raise _Refusal(f"{text} is beyond RAPID's num range (at most {RAPID_NUM_MAX:.8E} either way)",
                       *token_start(token))
    return int(text) if text.isdigit() else value


_OPENERS = {"LPAR", "LSQB", "LBRACE", "THEN", "DO", "TEST"}
_CLOSERS = {"RPAR", "RSQB", "RBRACE", "ENDIF", "ENDWHILE", "ENDFOR", "ENDTEST"}
_OPERATORS = {"ADD_OPERATOR", "STAR", "SLASH", "DIV", "MOD", "AND", "OR", "XOR", "NOT", "RELATIONAL_OPERATOR"}


def _depth_problem(text: str, path: str) -> DiagnosticError | None:
    """The first bracket or block nested deeper than :data:`~coldrt.limits.MAX_NESTING`, or operator
    past :data:`~coldrt.limits.MAX_OPERATORS` in one statement, found by the lexer alone: the syntax
    tree is a level deeper for each, and the transformer, the checks and the interpreter recurse once
    a level. ``ELSEIF … THEN`` opens no level (its IF did); text the lexer cannot read is left for the
    parser to report."""
    depth = operators = 0
    after_elseif = False
    try:
        for token in lark_parser().lex(text):
            if token.type in _OPENERS and not (token.type == "THEN" and after_elseif):
                depth += 1
                if depth > MAX_NESTING:
                    message = f"nested more than {MAX_NESTING} levels deep (brackets and blocks)"
                    return DiagnosticError([error(message, Span(path, *token_start(token)))])
            elif token.type in _CLOSERS:
                depth = max(depth - 1, 0)
            if token.type in _OPERATORS:
                operators += 1
            elif token.type == "SEMICOLON":
                operators = 0
            if operators > MAX_OPERATORS:
                message = f"more than {MAX_OPERATORS} operators in one statement"
                return DiagnosticError([error(message, Span(path, *token_start(token)))])
            if token.type in ("ELSEIF", "THEN"):
                after_elseif = token.type == "ELSEIF"
    except (UnexpectedInput, _Refusal):
        return None
    return None


class _Position(TypedDict):
    line: int
    col: int


def _at(start: Token | Meta) -> _Position:
    """The position fields of a node starting at a token or at a parse-tree node's first token."""
    line, col = token_start(start) if isinstance(start, Token) else (start.line, start.column)
    return {"line": line, "col": col}


class _DefaultPart:
    """The DEFAULT part of a TEST statement, until the statement collects it."""

    def __init__(self, body: tuple):
        self.body = body


class _BareNot:
    """A NOT that is not inside its own parentheses; only the logical chain may unwrap it."""

    def __init__(self, expr: Unary):
        self.expr = expr


@v_args(meta=True)
class _ExpressionRules(Transformer):
    """Expressions and call arguments; operators are nested by precedence, left to right."""

    def arguments(self, meta, children):
        return tuple(children)

    def required_argument(self, meta, children):
        name = str(children[0]) if len(children) == 3 else None
        return Argument(value=children[-1], name=name, **_at(meta))

    def optional_argument(self, meta, children):
        value = children[3] if len(children) == 4 else None
        return Argument(value=value, name=str(children[1]), optional=True, **_at(meta))

    def target(self, meta, children):
        return self._selected(children)

    def variable(self, meta, children):
        return self._selected(children)

    def _selected(self, children):
        first = children[0]
        expr: Expr = Identifier(name=str(first), **_at(first))
        for kind, payload in children[1:]:
            if kind == "component":
                expr = Component(base=expr, field=str(payload), **_at(first))
            else:
                expr = Index(base=expr, indices=payload, **_at(first))
        return expr

    def component_selector(self, meta, children):
        return ("component", children[0])

    def index_selector(self, meta, children):
        return ("index", tuple(children))

    def logical_chain(self, meta, children):
        operands, operators = children[0::2], children[1::2]
        for operand in operands[:-1]:
            if isinstance(operand, _BareNot):
                raise _Refusal(
                    UNSUPPORTED + "NOT before AND/OR/XOR without parentheses (RAPID leaves its reach "
                    "unclear); write (NOT a) AND b or NOT (a AND b)",
                    operand.expr.line,
                    operand.expr.col,
                )
        operands = [o.expr if isinstance(o, _BareNot) else o for o in operands]
        # AND binds tighter than OR and XOR; both levels associate to the left.
        terms, pending = [operands[0]], []
        for operator, operand in zip(operators, operands[1:]):
            if operator.type == "AND":
                left = terms.pop()
                terms.append(Binary(op="AND", left=left, right=operand, line=left.line, col=left.col))
            else:
                pending.append(operator.type)
                terms.append(operand)
        result = terms[0]
        for operator, operand in zip(pending, terms[1:]):
            result = Binary(op=operator, left=result, right=operand, line=result.line, col=result.col)
        return result

    def negation(self, meta, children):
        return _BareNot(Unary(op="NOT", operand=children[1], **_at(meta)))

    def relation(self, meta, children):
        left, operator, right = children
        return Binary(op=str(operator), left=left, right=right, **_at(meta))

    def sum(self, meta, children):
        items = list(children)
        if isinstance(items[0], Token):
            sign = items.pop(0)
            operand = items.pop(0)
            items.insert(0, Unary(op=str(sign), operand=operand, **_at(sign)))
        return self._left_associative(items)

    def product(self, meta, children):
        return self._left_associative(list(children))

    def _left_associative(self, items):
        result = items[0]
        for operator, operand in zip(items[1::2], items[2::2]):
            op = operator.type if operator.type in ("DIV", "MOD") else str(operator)
            result = Binary(op=op, left=result, right=operand, line=result.line, col=result.col)
        return result

    def number(self, meta, children):
        return Number(value=_number(children[0]), **_at(children[0]))

    def string(self, meta, children):
        return String(value=_decode_string(children[0]), **_at(children[0]))

    def true(self, meta, children):
        return Bool(value=True, **_at(children[0]))

    def false(self, meta, children):
        return Bool(value=False, **_at(children[0]))

    def aggregate(self, meta, children):
        return Aggregate(items=tuple(children), **_at(meta))

    def function_call(self, meta, children):
        args = children[1] if len(children) > 1 else ()
        return RapidFunctionCall(name=str(children[0]), args=args, **_at(meta))


@v_args(meta=True)
class _StatementRules(Transformer):
    """Statements, with IF branches and loop bodies as tuples of statements."""

    def assignment(self, meta, children):
        return Assignment(target=children[0], value=children[2], **_at(meta))

    def procedure_call(self, meta, children):
        args = children[1] if len(children) > 1 else ()
        return ProcedureCall(name=str(children[0]), args=args, **_at(meta))

    def return_statement(self, meta, children):
        return Return(**_at(meta))

    def retry_statement(self, meta, children):
        return Retry(**_at(meta))

    def trynext_statement(self, meta, children):
        return TryNext(**_at(meta))

    def raise_statement(self, meta, children):
        return Raise(errno=children[1] if len(children) > 1 else None, **_at(meta))

    def test_statement(self, meta, children):
        cases = tuple(c for c in children if isinstance(c, Case))
        default = next((c.body for c in children if isinstance(c, _DefaultPart)), None)
        return Test(subject=children[1], cases=cases, default=default, **_at(meta))

    def test_case(self, meta, children):
        values = tuple(c for c in children[1:-1] if not isinstance(c, Token))
        return Case(values=values, body=children[-1], **_at(meta))

    def default_case(self, meta, children):
        return _DefaultPart(children[-1])

    def compact_if(self, meta, children):
        condition, statement = children[1], children[2]
        return If(branches=(Branch(condition=condition, body=(statement,), **_at(meta)),), **_at(meta))

    def if_statement(self, meta, children):
        branches = [Branch(condition=children[1], body=children[3], **_at(meta))]
        orelse: tuple = ()
        for child in children[4:]:
            if isinstance(child, Branch):
                branches.append(child)
            elif isinstance(child, tuple):
                orelse = child
        return If(branches=tuple(branches), orelse=orelse, **_at(meta))

    def elseif_branch(self, meta, children):
        return Branch(condition=children[1], body=children[3], **_at(meta))

    def else_branch(self, meta, children):
        return children[1]

    def while_statement(self, meta, children):
        return While(condition=children[1], body=children[3], **_at(meta))

    def for_statement(self, meta, children):
        values = [c for c in children if not isinstance(c, Token)]
        has_step = any(isinstance(c, Token) and c.type == "STEP" for c in children)
        start, stop = values[0], values[1]
        step = values[2] if has_step else None
        return For(variable=str(children[1]), start=start, stop=stop, step=step, body=values[-1], **_at(meta))

    def block(self, meta, children):
        return tuple(children)


@v_args(meta=True)
class _ModuleRules(Transformer):
    """The module, its data declarations and its procedures with their parameters."""

    def start(self, meta, children):
        return children[0]

    def module(self, meta, children):
        name = children[1]
        attributes: tuple[str, ...] = ()
        declarations, procedures = [], []
        for child in children[2:]:
            if isinstance(child, tuple):
                attributes = child
            elif isinstance(child, DataDeclaration):
                declarations.append(child)
            elif isinstance(child, Procedure):
                procedures.append(child)
        return Module(
            name=str(name), attributes=attributes, declarations=tuple(declarations),
            procedures=tuple(procedures), comments=(), **_at(meta),
        )

    def module_attributes(self, meta, children):
        return tuple(children)

    def module_attribute(self, meta, children):
        return children[0].type

    def storage(self, meta, children):
        return children[0].type

    def access(self, meta, children):
        return children[0].type

    def dimensions(self, meta, children):
        return tuple(children)

    def declaration(self, meta, children):
        local = isinstance(children[0], Token) and children[0].type == "LOCAL"
        rest = children[1:] if local else children
        storage, type_name, name = rest[0], rest[1], rest[2]
        dims = rest[3] if len(rest) > 3 and isinstance(rest[3], tuple) else ()
        init = rest[-1] if isinstance(rest[-2], Token) and rest[-2].type == "ASSIGN" else None
        value = None if init is None else literal_value(init)
        return DataDeclaration(
            storage=storage, type=str(type_name), name=str(name), dims=dims, init=init, value=value,
            local=local, **_at(meta),
        )

    def procedure(self, meta, children):
        local = children[0].type == "LOCAL"
        name = children[2] if local else children[1]
        params: tuple[ProcedureParameter, ...] = ()
        declarations: list[DataDeclaration] = []
        body: list[Statement] = []
        handler = None
        for child in children:
            if isinstance(child, tuple):
                params = child
            elif isinstance(child, DataDeclaration):
                declarations.append(child)
            elif isinstance(child, ErrorHandler):
                handler = child
            elif isinstance(child, Statement):
                body.append(child)
        return Procedure(
            name=str(name), params=params, declarations=tuple(declarations), body=tuple(body),
            local=local, error_handler=handler, **_at(meta),
        )

    def error_handler(self, meta, children):
        numbers = next((c for c in children if isinstance(c, tuple)), ())
        body = tuple(c for c in children if not isinstance(c, (Token, tuple)))
        return ErrorHandler(numbers=numbers, body=body, **_at(meta))

    def error_numbers(self, meta, children):
        return tuple(children)

    def parameters(self, meta, children):
        return tuple(children)

    def parameter(self, meta, children):
        optional = isinstance(children[0], Token) and children[0].type == "BACKSLASH"
        rest = children[1:] if optional else children
        access = "IN"
        if isinstance(rest[0], str) and not isinstance(rest[0], Token):
            access, rest = rest[0], rest[1:]
        rank = rest[2] if len(rest) > 2 else 0
        return ProcedureParameter(
            type=str(rest[0]), name=str(rest[1]), access=access, optional=optional, array_rank=rank,
            **_at(meta),
        )

    def parameter_dimensions(self, meta, children):
        return len(children)


class _ToSyntaxTree(_ModuleRules, _StatementRules, _ExpressionRules):
    """Lark's parse tree → the syntax tree; names keep their spelling, keywords become upper-case."""


def parse_module(text: str, path: str) -> Module:
    """The syntax tree of ``text``, its comments included. Raises DiagnosticError at the first
    syntax error or construct outside the subset."""
    parser = lark_parser()
    too_deep = _depth_problem(text, path)
    if too_deep is not None:
        raise too_deep
    try:
        module = _ToSyntaxTree().transform(parser.parse(text))
    except _Refusal as refusal:
        raise _refused(refusal, path) from None
    except VisitError as failure:
        if isinstance(failure.orig_exc, _Refusal):
            raise _refused(failure.orig_exc, path) from None
        raise
    except UnexpectedInput as problem:
        message, line, col = describe_syntax_error(problem, text, parser)
        raise DiagnosticError([error(message, Span(path, line, col))]) from None
    comments = tuple(
        Comment(text=token.value[1:], **_at(token))
        for token in parser.lex(text, dont_ignore=True)
        if token.type == "COMMENT"
    )
    return replace(module, comments=comments, path=path)


def _refused(refusal: _Refusal, path: str) -> DiagnosticError:
    return DiagnosticError([error(refusal.message, Span(path, refusal.line, refusal.col))])
