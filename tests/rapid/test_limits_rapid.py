"""RAPID text past coldrt.limits: refused at file:line:col, quickly, never a traceback (issue 18)."""

import time

import pytest
from hypothesis import given, settings
from support.hostile import mutations, refused_only_with_diagnostics, sparse_file

from coldrt.diagnostics import DiagnosticError
from coldrt.limits import MAX_NESTING, MAX_OPERATORS, SourceKind
from coldrt.rapid.interpreter import Interpreter, RapidError
from coldrt.rapid.reader import read_rapid, read_rapid_file

MODULE = """MODULE M
VAR num x := 1;
PROC main()
  x := x + 2 * (3 - 1);
  IF x > 2 THEN
    WaitTime 0.5;
  ELSEIF x < 0 THEN
    x := 0;
  ENDIF
ENDPROC
ENDMODULE
"""


def module_with(statements: str) -> str:
    return f"MODULE M\nVAR num x;\nPROC main()\n{statements}\nENDPROC\nENDMODULE\n"


def errors(text: str) -> list[str]:
    with pytest.raises(DiagnosticError) as raised:
        read_rapid(text, "m.mod")
    return [f"{d.span.line}:{d.span.col}: {d.message}" for d in raised.value.diagnostics]


def test_the_sample_module_reads():
    assert read_rapid(MODULE, "m.mod").name == "M"


def test_a_wait_beyond_rapids_num_range_is_an_error_at_its_literal_not_a_pass_with_cycle_time_inf():
    assert errors(module_with("WaitTime 9E+999;")) == [
        "4:10: 9E+999 is beyond RAPID's num range (at most 3.40282347E+38 either way)"]
    assert errors(module_with("WaitTime 3.5E38;")) == [
        "4:10: 3.5E38 is beyond RAPID's num range (at most 3.40282347E+38 either way)"]
    read_rapid(module_with("x := 3.4E38;"), "m.mod")  # the largest num there is reads


def test_arithmetic_beyond_rapids_num_range_stops_the_program_at_its_line():
    seen = []
    interpreter = Interpreter(read_rapid(module_with("x := 3E38;\nx := x * 10;\nWaitTime x;"), "m.mod"),
                              lambda call, arguments: seen.append(call.name), lambda name: None)
    with pytest.raises(RapidError, match=r"3e\+38 \* 10 is beyond RAPID's num range") as stopped:
        interpreter.run()
    assert stopped.value.node.line == 5 and seen == []


def test_integers_of_4301_digits_are_refused_with_a_message():
    assert errors(module_with("x := " + "9" * 4301 + ";")) == ["4:6: a number of 4301 digits; at most 100 are read"]


def test_brackets_and_blocks_nested_too_deep_are_refused_at_the_first_level_too_many():
    assert errors(module_with("x := " + "(" * 3000 + "1" + ")" * 3000 + ";")) == [
        f"4:{6 + MAX_NESTING}: nested more than {MAX_NESTING} levels deep (brackets and blocks)"]
    blocks = "IF TRUE THEN\n" * 1000 + "x := 1;\n" + "ENDIF\n" * 1000
    assert errors(module_with(blocks)) == [
        f"{4 + MAX_NESTING}:9: nested more than {MAX_NESTING} levels deep (brackets and blocks)"]


def test_the_nesting_limit_itself_reads_and_elseif_opens_no_level():
    read_rapid(module_with("x := " + "(" * MAX_NESTING + "1" + ")" * MAX_NESTING + ";"), "m.mod")
    chain = "IF x = 0 THEN\nx := 1;\n" + "ELSEIF x = 1 THEN\nx := 2;\n" * (2 * MAX_NESTING) + "ENDIF"
    read_rapid(module_with(chain), "m.mod")


def test_a_statement_of_thousands_of_operators_is_refused():
    assert errors(module_with("x := " + "+".join(["1"] * 5000) + ";")) == [
        f"4:{6 + 2 * MAX_OPERATORS + 1}: more than {MAX_OPERATORS} operators in one statement"]


def test_a_10_mb_module_is_refused_by_its_size_at_once(tmp_path):
    path = tmp_path / "big.mod"
    sparse_file(path, 10 * 1024 * 1024)
    started = time.monotonic()
    limit = SourceKind.RAPID.max_bytes // 2**20
    with pytest.raises(DiagnosticError, match=f"more than the {limit} MiB a RAPID module"):
        read_rapid_file(path)
    assert time.monotonic() - started < 1


PIECES = ["(", ")", "[", "]", "{", "}", ";", ":=", "IF", "THEN", "ENDIF", "WHILE", "DO", "ENDWHILE", "9E+999", "1E38",
          "9" * 40, "+", "-", "*", "NOT", " ", "\n", '"', "\\", "!", "x", "ELSEIF"]


@settings(max_examples=300)
@given(mutations(MODULE, PIECES, joiner=" "))
def test_fuzz_a_mutated_module_gives_diagnostics_never_an_exception(text):
    refused_only_with_diagnostics(lambda: read_rapid(text, "m.mod"))
