"""The data a running RAPID program sees and the values of its expressions, apart from the statements
that run: :class:`coldrt.rapid.interpreter.Interpreter` walks the statements and asks an
:class:`Evaluator` for every name, value and assignment. Name lookup follows the controller: the
routine, its module, the other modules' data that is not LOCAL, ERRNO, predefined data, then the
caller's external names (the cell's signals).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from coldrt.limits import RAPID_NUM_MAX
from coldrt.rapid.data import (
    RECORD_FIELDS,
    RapidError,
    RecoverableError,
    Slot,
    as_bool,
    as_number,
    default_value,
    filled,
    part_of,
    predefined,
    replaced,
)
from coldrt.rapid.functions import is_robtarget, offs, rel_tool
from coldrt.rapid.subset import ERROR_NUMBERS
from coldrt.rapid.syntax_tree import (
    Aggregate,
    Binary,
    Bool,
    Component,
    DataDeclaration,
    Expr,
    Identifier,
    Index,
    Module,
    Number,
    Procedure,
    RapidFunctionCall,
    RapidNode,
    String,
    Unary,
)


@dataclass
class RoutineFrame:
    """A running routine: its procedure (None while module data is declared), its module, its
    parameters and routine data, and the error its ERROR handler is taking, if it is."""

    procedure: Procedure | None
    module: Module
    scope: dict[str, Slot] = field(default_factory=dict)
    handling: RecoverableError | None = None


class Evaluator:
    """The program's data and expressions; ``frames`` are the routines running, innermost last, and the
    lookup starts in the innermost (or in ``module`` when none runs)."""

    def __init__(self, module: Module, external: Callable[[str], Slot | None]):
        self.module = module
        self._external = external
        self._own_data: dict[int, dict[str, Slot]] = {}  # per module (by id): all its data, LOCAL included
        self._shared: dict[str, Slot] = {}  # the data of every module that is not LOCAL
        self.frames: list[RoutineFrame] = []
        self.errno = Slot("errnum", -1, constant=True)  # ERRNO: the error the running handler takes

    # -- data --------------------------------------------------------------------------------

    def declare_modules(self, modules: Sequence[Module]) -> None:
        """The modules' data, in order: later data may use earlier."""
        for module in modules:
            own = self._own_data.setdefault(id(module), {})
            self.frames.append(RoutineFrame(None, module))
            for declaration in module.declarations:
                own[declaration.name.lower()] = slot = self.declare(declaration)
                if not declaration.local:
                    self._shared.setdefault(declaration.name.lower(), slot)
            self.frames.pop()

    def declare(self, declaration: DataDeclaration) -> Slot:
        if declaration.init is not None:
            value = self.eval(declaration.init)
        elif declaration.dims:
            value = filled(tuple(self.integer(d) for d in declaration.dims), default_value(declaration.type))
        else:
            value = default_value(declaration.type)
        return Slot(declaration.type.lower(), value, constant=declaration.storage == "CONST")

    def slot(self, name: str, node: RapidNode) -> Slot:
        """Where ``name`` lives: the routine, its module, the other modules (not LOCAL), ERRNO and the
        controller's predefined data, then the caller's external names."""
        lowered = name.lower()
        here = self.frames[-1] if self.frames else RoutineFrame(None, self.module)
        for scope in (here.scope, self._own_data.get(id(here.module), {}), self._shared):
            if lowered in scope:
                return scope[lowered]
        if lowered == "errno":
            return self.errno
        known = predefined(name)
        if known is not None:
            return Slot(known[0], known[1], constant=True)
        external = self._external(name)
        if external is not None:
            return external
        raise RapidError(f"no data or signal named {name!r}", node)

    def variable(self, expr: Expr) -> Slot:
        """The variable an instruction writes to (``\\TimeFlag:=bFlag``)."""
        if not isinstance(expr, Identifier):
            raise RapidError("expected the name of a variable here", expr)
        slot = self.slot(expr.name, expr)
        if slot.constant:
            raise RapidError(f"{expr.name} is a constant; the instruction writes to it", expr)
        return slot

    def assign(self, target: Expr, value: Any, statement: RapidNode) -> None:
        path: list[int] = []
        while not isinstance(target, Identifier):
            if isinstance(target, Component):
                path.append(self._field_index(target))
            elif isinstance(target, Index):
                if len(target.indices) != 1:
                    raise RapidError("only one-dimensional element assignment is supported", target)
                path.append(self._element(target.base, target.indices[0]))
            else:
                raise RapidError("cannot assign to this", target)
            target = target.base
        slot = self.slot(target.name, target)
        if slot.constant:
            raise RapidError(f"{target.name} is a constant (CONST or a FOR variable)", statement)
        slot.value = replaced(slot.value, list(reversed(path)), value)

    def type_of(self, expr: Expr) -> str | None:
        """The RAPID type of a name, component or element expression, when it is known."""
        if isinstance(expr, Identifier):
            return self.slot(expr.name, expr).type
        if isinstance(expr, Component):
            base = self.type_of(expr.base)
            return dict(RECORD_FIELDS.get(base or "", ())).get(expr.field.lower())
        if isinstance(expr, Index):
            return self.type_of(expr.base)
        if isinstance(expr, RapidFunctionCall):
            return "robtarget"
        return None

    def _field_index(self, component: Component) -> int:
        base = self.type_of(component.base)
        fields = [name for name, _ in RECORD_FIELDS.get(base or "", ())]
        if component.field.lower() not in fields:
            raise RapidError(f"{base or 'this value'} has no component {component.field!r} "
                             f"(known: {', '.join(fields) or 'none'})", component)
        return fields.index(component.field.lower())

    def _element(self, base: Expr, index_expr: Expr) -> int:
        index = self.integer(index_expr)
        size = len(self.eval(base))
        if not 1 <= index <= size:
            raise RapidError(f"index {index} is outside 1..{size}", index_expr)
        return index - 1

    # -- expressions -------------------------------------------------------------------------

    def eval(self, expr: Expr) -> Any:
        if isinstance(expr, (Number, String, Bool)):
            return expr.value
        if isinstance(expr, Identifier):
            return self.slot(expr.name, expr).value
        if isinstance(expr, Aggregate):
            return tuple(self.eval(item) for item in expr.items)
        if isinstance(expr, Component):
            return part_of(self.eval(expr.base), self._field_index(expr), expr)
        if isinstance(expr, Index):
            value = self.eval(expr.base)
            for index_expr in expr.indices:
                value = part_of(value, self.integer(index_expr) - 1, index_expr)
            return value
        if isinstance(expr, Unary):
            operand = self.eval(expr.operand)
            if expr.op == "NOT":
                return not as_bool(operand, expr)
            number = as_number(operand, expr)
            return -number if expr.op == "-" else number
        if isinstance(expr, Binary):
            return self._binary(expr)
        if isinstance(expr, RapidFunctionCall):
            return self._function(expr)
        raise RapidError(f"cannot evaluate {type(expr).__name__}", expr)  # pragma: no cover

    def _binary(self, expr: Binary) -> Any:
        op = expr.op
        if op in ("AND", "OR", "XOR"):
            left = as_bool(self.eval(expr.left), expr.left)
            if op == "AND" and not left:
                return False
            if op == "OR" and left:
                return True
            right = as_bool(self.eval(expr.right), expr.right)
            return left != right if op == "XOR" else right
        left, right = self.eval(expr.left), self.eval(expr.right)
        if op == "=":
            return left == right
        if op == "<>":
            return left != right
        if op == "+" and isinstance(left, str) and isinstance(right, str):
            return left + right
        a, b = as_number(left, expr.left), as_number(right, expr.right)
        if op in ("/", "DIV", "MOD") and b == 0:
            raise RecoverableError(ERROR_NUMBERS["ERR_DIVZERO"], "division by zero", expr)
        operations = {
            "+": lambda: a + b, "-": lambda: a - b, "*": lambda: a * b, "/": lambda: a / b,
            "DIV": lambda: int(a / b), "MOD": lambda: int(math.fmod(a, b)),
            "<": lambda: a < b, "<=": lambda: a <= b, ">": lambda: a > b, ">=": lambda: a >= b,
        }
        result = operations[op]()
        if not isinstance(result, bool) and not abs(result) <= RAPID_NUM_MAX:
            raise RapidError(f"{a:g} {op} {b:g} is beyond RAPID's num range (at most {RAPID_NUM_MAX:.8E} either way)",
                             expr)
        return result

    def _function(self, call: RapidFunctionCall) -> Any:
        required = [self.eval(expr) for expr in call.required()]
        options = {name: self.eval(a.value) for name, a in call.options().items() if a.value is not None}
        target = required[0]
        if not is_robtarget(target):
            raise RapidError(f"{call.name} needs a robtarget as its first argument", call)
        shift = [as_number(v, call) for v in required[1:4]]
        if call.name.lower() == "offs":
            return offs(target, shift)
        return rel_tool(target, shift, [as_number(options.get(key, 0), call) for key in ("rx", "ry", "rz")])

    def truth(self, expr: Expr) -> bool:
        return as_bool(self.eval(expr), expr)

    def number(self, expr: Expr) -> float:
        return as_number(self.eval(expr), expr)

    def integer(self, expr: Expr) -> int:
        value = self.number(expr)
        if value != int(value):
            raise RapidError(f"expected a whole number, found {value}", expr)
        return int(value)
