"""How a diagnostic shows its source line: whole when it is short, and only the part around the column,
marked as cut, when a file has a line too long to print (a minified or binary file: issue 18)."""

from coldrt.diagnostics import SHOWN_LINE, Span, error, render_text


def _shown(line: str, column: int, end: int | None = None) -> tuple[str, str]:
    text = render_text(error("bad", Span("f.toml", 1, column, 1 if end else None, end)), line + "\n")
    _, source, caret = text.split("\n")
    return source[2:], caret[2:]


def test_a_short_line_is_shown_whole_with_the_caret_under_the_column():
    source, caret = _shown("count = -1", 9, 11)
    assert source == "count = -1"
    assert caret == "        ^~"


def test_a_long_line_is_shown_around_the_column_and_the_caret_stays_under_it():
    line = "x" * 5000 + "BAD" + "y" * 5000
    source, caret = _shown(line, 5001, 5004)
    assert len(source) <= SHOWN_LINE + 6
    assert source.startswith("...") and source.endswith("...")
    assert source[caret.index("^"):caret.index("^") + 3] == "BAD"
    assert caret.endswith("^~~")


def test_a_long_line_cut_only_at_its_end_when_the_column_is_near_its_start():
    source, caret = _shown("BAD" + "y" * 1000, 1, 4)
    assert source.startswith("BADy") and source.endswith("...")
    assert caret == "^~~"
