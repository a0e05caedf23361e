"""The RAPID reader: every construct of the subset, positions, and refusals with file:line:col."""

from importlib import resources

import pytest
from hypothesis import given
from hypothesis import strategies as st
from support.paths import ROOT

from coldrt.diagnostics import DiagnosticError
from coldrt.rapid.reader import read_rapid, read_rapid_file
from coldrt.rapid.syntax_tree import (
    Aggregate,
    Assignment,
    Binary,
    Bool,
    Component,
    For,
    Identifier,
    If,
    Index,
    Number,
    ProcedureCall,
    RapidFunctionCall,
    Return,
    String,
    Unary,
    While,
    calls,
)

EXAMPLE = ROOT / "examples" / "rapid" / "machine_tending.mod"
NINES = (9e9,) * 6


def module_with(body: str, data: str = "") -> str:
    """A module with ``data`` declarations and ``body`` as the statements of PROC main."""
    return f"MODULE m\n{data}  PROC main()\n{body}  ENDPROC\nENDMODULE\n"


def main_body(body: str, data: str = ""):
    return read_rapid(module_with(body, data)).procedure("main").body


def only_expression(text: str):
    (statement,) = main_body(f"    x := {text};\n")
    return statement.value


def refusal(text: str) -> tuple[int, int, str]:
    with pytest.raises(DiagnosticError) as raised:
        read_rapid(text, "cell.mod")
    first = raised.value.diagnostics[0]
    assert str(raised.value).startswith(f"cell.mod:{first.span.line}:{first.span.col}: error: ")
    return first.span.line, first.span.col, first.message


# ------------------------------------------------------------------------------------------------
# The hand-written example


def test_example_program_values():
    module = read_rapid_file(EXAMPLE)
    assert module.name == "MachineTending" and module.path == str(EXAMPLE)
    assert module.value_of("pFeeder") == ((120.5, -80, 25), (0, 0, 1, 0), (-1, 0, -1, 0), NINES)
    assert module.value_of("pLathe")[1] == (0.707107, 0, 0.707107, 0)
    assert module.value_of("jHome") == ((0, 0, 0, 0, 30, 0), NINES)
    assert module.value_of("tGripper") == (True, ((0, 0, 120), (1, 0, 0, 0)), (0.8, (0, 0, 50), (1, 0, 0, 0), 0, 0, 0))
    assert module.value_of("wobjCell") == (False, True, "", ((400, -200, 0), (1, 0, 0, 0)), ((0, 0, 0), (1, 0, 0, 0)))
    assert module.declaration("nHeights").value == (25, 30.5, -0.2)
    tool = module.declaration("tGripper")
    assert (tool.storage, tool.type, tool.line, tool.col) == ("PERS", "tooldata", 5, 3)
    assert [p.name for p in module.procedures] == ["main", "Pick", "LoadLathe", "UnloadLathe", "Drop"]


def test_example_main_flattens_in_order_with_lines():
    module = read_rapid_file(EXAMPLE)
    main = [(c.line, c.name) for c in calls(module)]
    assert main == [
        (18, "MoveAbsJ"), (21, "Pick"), (22, "LoadLathe"), (24, "WaitDI"), (25, "UnloadLathe"),
        (26, "Drop"), (30, "MoveAbsJ"), (31, "TPWrite"),
    ]
    first_move = calls(module)[0]
    assert first_move.required() == tuple(first_move.args[i].value for i in range(4))
    assert first_move.option("wobj").value == Identifier(line=18, col=48, name="wobjCell")
    (loop,) = [s for s in module.procedure("main").body if isinstance(s, While)]
    assert loop.condition == Binary(
        op="<",
        left=Identifier(line=20, col=11, name="nParts"),
        right=Identifier(line=20, col=20, name="nBatch"),
        line=20,
        col=11,
    )
    pick = [c.name for c in calls(module, "pick")]
    assert pick == ["MoveJ", "MoveL", "SetDO", "WaitTime", "MoveL"]
    approach = calls(module, "Pick")[0].required()[0]
    assert isinstance(approach, RapidFunctionCall) and approach.name == "Offs"
    assert (approach.line, approach.col) == (35, 11)
    signal, value = calls(module, "Pick")[2].required()
    assert signal == Identifier(line=37, col=11, name="doGripperClose") and value == Number(line=37, col=27, value=1)
    assert [c.line for c in module.comments] == [2, 3, 23]
    assert module.comments[2].col == 7 and module.comments[2].text.startswith(" the lathe runs")


def test_two_gripper_example_loops_and_branches():
    module = read_rapid_file(EXAMPLE.with_name("two_grippers.mod"))
    assert [(c.line, c.name, [str(getattr(a, "name", "")) for a in c.required()[:2]]) for c in calls(module)] == [
        (15, "ConfL", []),
        (16, "MoveAbsJ", ["jHome", "v1000"]),
        (18, "Grasp", ["pIn", "tGripA"]),
        (20, "WaitDI", ["diMillDone", ""]),
        (21, "Grasp", ["pMill", "tGripB"]),
        (23, "Release", ["pMill", "tGripA"]),
        (24, "SetDO", ["doMillStart", ""]),
        (25, "Release", ["pOut", "tGripB"]),
        (27, "WaitDI", ["diMillDone", ""]),
        (28, "Grasp", ["pMill", "tGripB"]),
        (29, "Release", ["pOut", "tGripB"]),
        (30, "MoveAbsJ", ["jHome", "v1000"]),
    ]
    (loop,) = [s for s in module.procedure("main").body if isinstance(s, For)]
    assert loop.stop == Identifier(line=17, col=21, name="nCycles") and module.value_of("nCycles") == 4
    grasp = module.procedure("grasp")
    assert grasp.local and [(p.access, p.type) for p in grasp.params] == [
        ("IN", "robtarget"), ("PERS", "tooldata"), ("VAR", "signaldo"),
    ]
    assert module.value_of("tGripB")[1][0] == (0, -60, 110)


def test_grammar_ships_inside_the_package():
    assert resources.files("coldrt.rapid").joinpath("rapid.lark").is_file()


# ------------------------------------------------------------------------------------------------
# Every construct of the subset


def test_module_attributes_local_data_and_case_insensitive_keywords():
    module = read_rapid(
        "module Tools (SYSMODULE, nostepin)\n"
        "  local const num a := 1;\n"
        "  Pers string s := \"x\";\n"
        "  var bool flag;\n"
        "  local proc helper()\n"
        "    return;\n"
        "  endproc\n"
        "EndModule\n"
    )
    assert module.attributes == ("SYSMODULE", "NOSTEPIN")
    a, s, flag = module.declarations
    assert (a.local, a.storage, a.value) == (True, "CONST", 1)
    assert (s.local, s.storage, s.value) == (False, "PERS", "x")
    assert flag.init is None and flag.value is None
    helper = module.procedure("HELPER")
    assert helper.local and helper.body == (Return(line=6, col=5),)


def test_arrays_with_dimensions_and_nested_values():
    module = read_rapid(
        "MODULE m\n"
        "  CONST num grid{2, 3} := [[1, 2, 3], [4, 5, 6]];\n"
        "  VAR robtarget slots{2} := [[[1,2,3],[1,0,0,0],[0,0,0,0],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]],"
        "[[4,5,6],[1,0,0,0],[0,0,0,0],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]]];\n"
        "ENDMODULE\n"
    )
    grid = module.declaration("grid")
    assert grid.dims == (Number(line=2, col=18, value=2), Number(line=2, col=21, value=3))
    assert grid.value == ((1, 2, 3), (4, 5, 6))
    assert module.value_of("slots")[1][0] == (4, 5, 6)


def test_signal_declarations_and_references_between_data():
    module = read_rapid(
        "MODULE m\n"
        "  VAR signaldo doGrip;\n"
        "  CONST robtarget p1 := [[1,2,3],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];\n"
        "  CONST robtarget p2 := p1;\n"
        "  CONST num side := 10;\n"
        "  CONST pos corner := [side, -side, 0];\n"
        "ENDMODULE\n"
    )
    assert module.declaration("doGrip").type == "signaldo"
    assert module.declaration("p2").value is None
    assert module.value_of("p2") == module.value_of("p1")
    assert module.value_of("corner") == (10, -10, 0)


def test_values_that_are_not_constants_are_refused_with_their_position():
    module = read_rapid(
        "MODULE m\n  CONST num a := b;\n  CONST num b := a;\n  CONST num c := 1 + 2;\n  VAR num d;\nENDMODULE\n"
    )
    with pytest.raises(ValueError, match="defined in terms of itself"):
        module.value_of("a")
    with pytest.raises(ValueError, match=r"<rapid>:4:18: not a constant"):
        module.value_of("c")
    with pytest.raises(ValueError, match="without a value"):
        module.value_of("d")
    with pytest.raises(KeyError):
        module.value_of("nothing")


def test_procedure_parameters():
    module = read_rapid(
        "MODULE m\n"
        "  PROC place(robtarget target, VAR num count, PERS tooldata tool, INOUT num total,"
        " num heights{*}, \\switch slow, \\num speed)\n"
        "    count := count + 1;\n"
        "  ENDPROC\n"
        "ENDMODULE\n"
    )
    params = module.procedure("place").params
    assert [(p.name, p.type, p.access, p.optional, p.array_rank) for p in params] == [
        ("target", "robtarget", "IN", False, 0),
        ("count", "num", "VAR", False, 0),
        ("tool", "tooldata", "PERS", False, 0),
        ("total", "num", "INOUT", False, 0),
        ("heights", "num", "IN", False, 1),
        ("slow", "switch", "IN", True, 0),
        ("speed", "num", "IN", True, 0),
    ]


def test_local_routine_data_comes_before_statements():
    procedure = read_rapid(
        "MODULE m\n  PROC main()\n    VAR num i := 0;\n    i := i + 1;\n  ENDPROC\nENDMODULE\n"
    ).procedure("main")
    assert procedure.declarations[0].name == "i" and procedure.declarations[0].line == 3
    assert isinstance(procedure.body[0], Assignment) and procedure.body[0].line == 4
    line, col, message = refusal("MODULE m\n  PROC main()\n    i := 1;\n    VAR num j;\n  ENDPROC\nENDMODULE\n")
    assert (line, col) == (4, 5) and message.startswith("expected") and "found 'VAR'" in message


def test_motion_and_io_instructions():
    body = main_body(
        "    MoveAbsJ jHome, v1000, z50, tool0;\n"
        "    MoveJ Offs(p, 0, 0, 100), v500, z10, tool0\\WObj:=wobj0;\n"
        "    MoveL RelTool(p, 0, 0, -50\\Rz:=90), v100, fine, tool0, \\WObj:=wobj0;\n"
        "    SetDO doGrip, 1;\n"
        "    Set doLamp;\n"
        "    Reset doLamp;\n"
        "    WaitDI diDone, 1\\MaxTime:=30;\n"
        "    WaitTime 0.5;\n"
        "    TPWrite \"parts: \"\\Num:=n;\n"
        "    ConfL\\Off;\n"
        "    Stop;\n"
    )
    assert all(isinstance(s, ProcedureCall) for s in body)
    assert [s.name for s in body] == [
        "MoveAbsJ", "MoveJ", "MoveL", "SetDO", "Set", "Reset", "WaitDI", "WaitTime", "TPWrite", "ConfL", "Stop",
    ]
    assert [s.line for s in body] == list(range(3, 14))
    reltool = body[2].required()[0]
    assert reltool.name == "RelTool" and reltool.args[3].value == Unary(
        op="-", operand=Number(line=5, col=29, value=50), line=5, col=28
    )
    assert reltool.args[4].optional and reltool.args[4].name == "Rz"
    assert body[2].option("WObj").value == Identifier(line=5, col=67, name="wobj0")
    assert body[6].option("maxtime").value == Number(line=9, col=31, value=30)
    off = body[9].option("Off")
    assert off.optional and off.value is None
    assert body[10].args == ()


def test_named_required_arguments_are_kept():
    (call,) = main_body("    WaitTime Time:=2;\n")
    assert call.args[0].name == "Time" and call.required() == (Number(line=3, col=20, value=2),)


def test_assignments_to_components_and_elements():
    first, second = main_body("    p.trans.z := 5;\n    grid{1, i + 1} := 0;\n")
    assert first.target == Component(
        base=Component(base=Identifier(line=3, col=5, name="p"), field="trans", line=3, col=5), field="z", line=3, col=5
    )
    assert isinstance(second.target, Index) and len(second.target.indices) == 2


def test_if_elseif_else_and_compact_if():
    first, compact = main_body(
        "    IF n = 1 THEN\n"
        "      Stop;\n"
        "    ELSEIF n <> 2 THEN\n"
        "      WaitTime 1;\n"
        "    ELSE\n"
        "      WaitTime 2;\n"
        "    ENDIF\n"
        "    IF done Stop;\n"
    )
    assert isinstance(first, If) and len(first.branches) == 2
    assert first.branches[1].condition.op == "<>" and first.branches[1].line == 5
    assert [s.line for s in first.orelse] == [8]
    assert isinstance(compact, If) and compact.orelse == () and compact.branches[0].body[0].name == "Stop"


def test_while_and_for_loops():
    loop, counted, plain = main_body(
        "    WHILE TRUE DO\n"
        "      WaitTime 1;\n"
        "    ENDWHILE\n"
        "    FOR i FROM 10 TO 1 STEP -1 DO\n"
        "      WaitTime i;\n"
        "    ENDFOR\n"
        "    FOR k FROM 1 TO 3 DO\n"
        "    ENDFOR\n"
    )
    assert isinstance(loop, While) and loop.condition == Bool(line=3, col=11, value=True)
    assert isinstance(counted, For) and counted.variable == "i"
    assert (counted.start.value, counted.stop.value) == (10, 1)
    assert counted.step == Unary(op="-", operand=Number(line=6, col=30, value=1), line=6, col=29)
    assert plain.step is None and plain.body == ()


def test_calls_descend_into_every_block_in_source_order():
    module = read_rapid(
        module_with(
            "    IF a THEN\n"
            "      WaitTime 1;\n"
            "    ELSEIF b THEN\n"
            "      WaitTime 2;\n"
            "    ELSE\n"
            "      WHILE c DO\n"
            "        FOR i FROM 1 TO 2 DO\n"
            "          WaitTime 3;\n"
            "        ENDFOR\n"
            "      ENDWHILE\n"
            "    ENDIF\n"
            "    Stop;\n"
        )
    )
    assert [(c.line, c.name) for c in calls(module)] == [
        (4, "WaitTime"), (6, "WaitTime"), (10, "WaitTime"), (14, "Stop")]


def test_procedure_calls_with_arguments_are_checked_against_the_procedure():
    module = read_rapid(
        "MODULE m\n"
        "  PROC go(num a, \\switch fast, \\num slow)\n"
        "    WaitTime a;\n"
        "  ENDPROC\n"
        "  PROC main()\n"
        "    go 1;\n"
        "    go 2\\fast;\n"
        "    go 3, \\slow:=4;\n"
        "  ENDPROC\n"
        "ENDMODULE\n"
    )
    assert [c.option("fast") is not None for c in calls(module)] == [False, True, False]


def test_expressions_and_precedence():
    assert only_expression("1 + 2 * 3") == Binary(
        op="+", left=Number(line=3, col=10, value=1),
        right=Binary(op="*", left=Number(line=3, col=14, value=2), right=Number(line=3, col=18, value=3),
                     line=3, col=14),
        line=3, col=10,
    )
    assert only_expression("a OR b AND c").op == "OR"
    assert only_expression("a OR b AND c").right.op == "AND"
    assert only_expression("a AND b XOR c").op == "XOR"
    assert only_expression("(a OR b) AND c").op == "AND"
    assert only_expression("10 DIV 3 MOD 2") == Binary(
        op="MOD",
        left=Binary(op="DIV", left=Number(line=3, col=10, value=10), right=Number(line=3, col=17, value=3),
                    line=3, col=10),
        right=Number(line=3, col=23, value=2),
        line=3, col=10,
    )
    assert only_expression("8 - 2 - 1").left.op == "-"
    assert only_expression("-x + 1").left == Unary(op="-", operand=Identifier(line=3, col=11, name="x"), line=3, col=10)
    assert only_expression("a <= b + 1").op == "<="
    assert only_expression("NOT a").op == "NOT"
    assert only_expression("a AND NOT b").right == Unary(
        op="NOT", operand=Identifier(line=3, col=20, name="b"), line=3, col=16
    )
    assert only_expression("(NOT a) OR b").left.op == "NOT"
    assert only_expression("NOT a < b").operand.op == "<"
    assert only_expression("[1, [2, 3]]") == Aggregate(
        items=(Number(line=3, col=11, value=1), Aggregate(
            items=(Number(line=3, col=15, value=2), Number(line=3, col=18, value=3)), line=3, col=14)),
        line=3, col=10,
    )
    assert only_expression("p.trans.x * 2").left == Component(
        base=Component(base=Identifier(line=3, col=10, name="p"), field="trans", line=3, col=10),
        field="x",
        line=3,
        col=10,
    )
    assert only_expression("FALSE") == Bool(line=3, col=10, value=False)


def test_number_and_string_literals():
    assert only_expression("42") == Number(line=3, col=10, value=42)
    assert only_expression("0.5").value == 0.5
    assert only_expression(".25").value == 0.25
    assert only_expression("9E+09").value == 9e9
    assert only_expression("-245E-2") == Unary(op="-", operand=Number(line=3, col=11, value=2.45), line=3, col=10)
    assert only_expression('"He said ""go"" \\\\ \\41\\07"') == String(line=3, col=10, value='He said "go" \\ A\x07')
    assert only_expression('""') == String(line=3, col=10, value="")


# ------------------------------------------------------------------------------------------------
# Refusals: the right place and the right words


UNSUPPORTED = "not supported by coldc's RAPID reader: "


@pytest.mark.parametrize(
    "text, line, col, message",
    [
        ("MODULE m\n  TRAP t\n  ENDTRAP\nENDMODULE\n", 2, 3, UNSUPPORTED + "TRAP routines"),
        ("MODULE m\n  FUNC num f()\n    RETURN 1;\n  ENDFUNC\nENDMODULE\n", 2, 3, UNSUPPORTED + "FUNC routines"),
        ("MODULE m\n  RECORD r\n    num a;\n  ENDRECORD\nENDMODULE\n", 2, 3, UNSUPPORTED + "RECORD type definitions"),
        ("MODULE m\n  TASK PERS num n := 1;\nENDMODULE\n", 2, 3, UNSUPPORTED + "TASK data"),
        (module_with("    GOTO again;\n"), 3, 5, UNSUPPORTED + "GOTO"),
        (module_with("    again:\n"), 3, 10, UNSUPPORTED + "labels"),
        (module_with("    Stop;\n  UNDO\n    Stop;\n"), 4, 3, UNSUPPORTED + "UNDO handlers"),
        (module_with("    CONNECT intno WITH handler;\n"), 3, 5, UNSUPPORTED + "interrupts"),
        (module_with('    %"go"%;\n'), 3, 5, UNSUPPORTED + "late-binding calls"),
        (module_with("    go \\a?b;\n"), 3, 10, UNSUPPORTED + "conditional arguments"),
        (module_with("    EXIT;\n"), 3, 5, UNSUPPORTED + "EXIT"),
        (module_with("    x := CRobT(\\Tool:=tool0);\n"), 3, 10, UNSUPPORTED + "the function CRobT"),
        (module_with("    MoveL \\Conc, p, v100, fine, tool0;\n"), 3, 11,
         UNSUPPORTED + "the optional argument \\Conc of MoveL"),
        (module_with("    WaitUntil TRUE;\n"), 3, 5, "unknown procedure WaitUntil"),
        (module_with("    IF NOT a AND b Stop;\n"), 3, 8, UNSUPPORTED + "NOT before AND/OR/XOR"),
        (module_with("    x := NOT a OR b;\n"), 3, 10, UNSUPPORTED + "NOT before AND/OR/XOR"),
        ("MODULE m\n  PROC MoveL()\n  ENDPROC\nENDMODULE\n", 2, 3,
         UNSUPPORTED + "a procedure named like the instruction MoveL"),
        ("MODULE m\n  PROC p(\\num a | num b)\n  ENDPROC\nENDMODULE\n", 2, 17, UNSUPPORTED + "alternative parameters"),
    ],
)
def test_unsupported_constructs(text, line, col, message):
    found_line, found_col, found_message = refusal(text)
    assert (found_line, found_col) == (line, col)
    assert found_message.startswith(message), found_message


@pytest.mark.parametrize(
    "text, line, col, message",
    [
        (module_with("    Stop\n"), 3, 9, "expected ';' at the end of the statement"),
        ("MODULE m\n  PROC main()\n    Stop;\n", 4, 1, "unexpected end of file; expected"),
        (module_with("    x := 1 +;\n"), 3, 13, "expected a name, a number, a string"),
        (module_with("    x := 1 # 2;\n"), 3, 12, "unexpected character '#'"),
        ("MODULE m\n  VAR num if := 1;\nENDMODULE\n", 2, 11,
         "expected a name, found 'if' (IF is a RAPID reserved word"),
        ("MODULE m\n  VAR num a{2} := {1, 2};\nENDMODULE\n", 2, 19, "expected a name"),
        ('MODULE m\n  VAR string s := "abc;\nENDMODULE\n', 2, 19, "unterminated string"),
        ('MODULE m\n  VAR string s := "ab\\q";\nENDMODULE\n', 2, 22, "a \\ in a string starts a character code"),
        ('MODULE m\n  VAR string s := "' + "x" * 81 + '";\nENDMODULE\n', 2, 19, "string of 81 characters"),
        ("MODULE m\n  VAR num " + "a" * 33 + ";\nENDMODULE\n", 2, 11, "identifier " + "a" * 32 + "… is longer"),
        ("MODULE m\n  VAR num é;\nENDMODULE\n", 2, 11, "unexpected character 'é'"),
        ("MODULE m\nENDMODULE\nMODULE n\nENDMODULE\n", 3, 1, "expected end of file, found 'MODULE'"),
    ],
)
def test_syntax_errors(text, line, col, message):
    found_line, found_col, found_message = refusal(text)
    assert (found_line, found_col) == (line, col)
    assert found_message.startswith(message), found_message


def test_array_values_in_braces_get_a_hint():
    *_, message = refusal("MODULE m\n  VAR num a{2} := {1, 2};\nENDMODULE\n")
    assert message.endswith("(RAPID writes array values in brackets: [1, 2, 3])")


@pytest.mark.parametrize(
    "text, line, col, message",
    [
        ("MODULE m\n  VAR num a := 1;\n  VAR num A := 2;\nENDMODULE\n", 3, 3, "A is declared twice in module m"),
        ("MODULE m\n  PROC p(num a)\n    VAR num a;\n  ENDPROC\nENDMODULE\n", 3, 5,
         "a is declared twice in procedure p"),
        ("MODULE m\n  VAR num a{3} := [1, 2];\nENDMODULE\n", 2, 3,
         "a has dimension {3} but is initialised with 2 values"),
        ("MODULE m\n  VAR num a{2, 2} := [[1, 2], [3]];\nENDMODULE\n", 2, 3,
         "a has dimension {2} but is initialised with 1 values"),
        (module_with("    MoveL p, v100, fine;\n"), 3, 5,
         "MoveL takes 4 required argument(s) (ToPoint, Speed, Zone, Tool), found 3"),
        (module_with("    x := Offs(p, 1, 2);\n"), 3, 10, "Offs takes 4 required argument(s)"),
        (module_with("    WaitTime Delay:=1;\n"), 3, 14, "argument Delay of WaitTime is in the place of Time"),
        (module_with("    MoveL p, v100, fine, tool0\\WObj:=w\\WObj:=w;\n"), 3, 39, "\\WObj is given twice"),
        (module_with("    MoveL p, v100, fine, tool0\\WObj;\n"), 3, 31, "\\WObj of MoveL needs a value"),
        (module_with("    ConfL\\Off:=1;\n"), 3, 10, "\\Off of ConfL is a switch and takes no value"),
        (
            "MODULE m\n  PROC go(num a)\n  ENDPROC\n  PROC main()\n    go 1\\fast;\n  ENDPROC\nENDMODULE\n",
            5, 9, "procedure go has no optional parameter \\fast",
        ),
        (
            "MODULE m\n  PROC go(num a)\n  ENDPROC\n  PROC main()\n    go;\n  ENDPROC\nENDMODULE\n",
            5, 5, "go takes 1 required argument(s) (a), found 0",
        ),
    ],
)
def test_module_checks(text, line, col, message):
    found_line, found_col, found_message = refusal(text)
    assert (found_line, found_col) == (line, col)
    assert found_message.startswith(message), found_message


def test_every_module_problem_is_reported_at_once():
    with pytest.raises(DiagnosticError) as raised:
        read_rapid(module_with("    WaitUntil TRUE;\n    WaitTime;\n"))
    assert [(d.span.line, d.span.col) for d in raised.value.diagnostics] == [(3, 5), (4, 5)]


def test_file_problems_are_diagnostics(tmp_path):
    with pytest.raises(DiagnosticError, match=r"missing\.mod:1:1: error: cannot read the file"):
        read_rapid_file(tmp_path / "missing.mod")
    latin = tmp_path / "latin.mod"
    latin.write_bytes("MODULE m\n  ! Fr\xe4se\nENDMODULE\n".encode("latin-1"))
    with pytest.raises(DiagnosticError, match=r"latin\.mod:1:1: error: cannot read the file: it is not UTF-8 text"):
        read_rapid_file(latin)


# ------------------------------------------------------------------------------------------------
# Values of any shape read back as written

numbers = st.one_of(
    st.integers(min_value=0, max_value=10**9),
    st.floats(min_value=-1e30, max_value=1e30, allow_nan=False, allow_infinity=False),
)
values = st.recursive(numbers, lambda inner: st.lists(inner, min_size=1, max_size=4).map(tuple), max_leaves=20)


def as_rapid(value) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(as_rapid(item) for item in value) + "]"
    return repr(value)


def flatten(value):
    return [leaf for item in value for leaf in flatten(item)] if isinstance(value, tuple) else [value]


@given(values)
def test_declared_values_read_back(value):
    module = read_rapid(f"MODULE m\n  CONST num data := {as_rapid(value)};\nENDMODULE\n")
    assert module.declaration("data").value == value
    assert module.value_of("data") == value
    assert [type(v) for v in flatten(module.value_of("data"))] == [type(v) for v in flatten(value)]
