"""COLD grammars past coldrt.limits: refused at file:line:col by `coldc check`, never a crash (issue 18)."""

from click.testing import CliRunner
from support.cold import HEADER, diagnose
from support.hostile import sparse_file

from coldc.cold.checker import compile_file
from coldc.commands.cli import main
from coldrt.limits import SourceKind

WINDOW_OF_310_DIGITS = HEADER + 'rule a = "this" & @point:g within ' + "9" * 310 + "s => g;\n"


def test_a_fusion_window_of_310_digits_is_an_error_at_the_fusion(tmp_path):
    assert diagnose(tmp_path, WINDOW_OF_310_DIGITS) == [
        ("error", "this fusion window is longer than the 86400 s a time may be (docs/limits.md)", 3, 17)]


def test_coldc_check_and_build_refuse_the_window_with_its_place(tmp_path):
    grammar = tmp_path / "window.cold"
    grammar.write_text(WINDOW_OF_310_DIGITS, encoding="utf-8")
    for command in (["check", str(grammar)], ["build", str(grammar), "-o", str(tmp_path / "out")]):
        result = CliRunner().invoke(main, command)
        assert result.exit_code == 1, result.output
        assert f"{grammar}:3:17: error: this fusion window is longer" in result.output


def test_a_window_of_a_day_is_still_a_window(tmp_path):
    assert diagnose(tmp_path, HEADER + 'rule a = "this" & @point:g within 86400s => g;\n') == []


def test_a_grammar_larger_than_the_limit_is_refused_by_its_size_unread(tmp_path):
    grammar = sparse_file(tmp_path / "big.cold", SourceKind.COLD.max_bytes + 1)
    _, diagnostics = compile_file(str(grammar))
    assert [(d.span.line, d.message) for d in diagnostics] == [
        (1, f"cannot read '{grammar}': it has {SourceKind.COLD.max_bytes + 1:,} bytes, more than the 1 MiB a COLD "
            "grammar may have")]
