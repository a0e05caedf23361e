"""``pronounce "word" as "words";`` and ``pronounce "word" as phones "...";``: written, checked, formatted."""

from __future__ import annotations

from support.cold import HEADER, diagnose

from coldc.cold.checker import compile_file
from coldc.cold.formatter import format_source
from coldc.cold.ir import Pronunciation
from coldc.cold.parser import parse

GRAMMAR = 'grammar g;\n' + HEADER + 'start r;\nrule r = "infeed" | "mill1";\n'


def test_spoken_forms_of_every_file_reach_the_checked_grammar(tmp_path):
    (tmp_path / "spoken.cold").write_text('grammar spoken;\npronounce "mill1" as phones "M IH L W AH N";\n',
                                          encoding="utf-8")
    path = tmp_path / "grammar.cold"
    path.write_text(GRAMMAR + 'import "spoken.cold";\npronounce "infeed" as "in feed";\n', encoding="utf-8")
    grammar, diagnostics = compile_file(str(path))
    assert grammar is not None and not diagnostics
    assert [(p.word, p.spoken, p.phones) for p in grammar.pronunciations] == [
        ("infeed", ("in", "feed"), False), ("mill1", ("M", "IH", "L", "W", "AH", "N"), True)]
    assert all(isinstance(p, Pronunciation) for p in grammar.pronunciations)


def test_each_mistake_in_a_spoken_form_is_reported_where_it_was_written(tmp_path):
    found = diagnose(tmp_path, GRAMMAR + '\n'.join([
        'pronounce "in feed" as "in feed";',
        'pronounce "infeed" as "";',
        'pronounce "infeed" as phones "ih n";',
        'pronounce "infeed" as "In Feed";',
        'pronounce "mill1" as "mill one";',
        'pronounce "mill1" as "mill won";',
        'pronounce "lathe" as "lay the";']) + '\n')
    assert found == [
        ("error", 'a spoken form is given for one word: "in feed" is not one word (give each word of a phrase'
                  " its own)", 6, 11),
        ("error", "an empty spoken form says nothing", 7, 23),
        ("error", 'phones are written in upper case, as in the dictionary: write "IH N"', 8, 30),
        ("error", 'a spoken form is written in lower-case words: write "in feed" (or \'as phones "..."\' for'
                  " ARPAbet phones)", 9, 23),
        ("error", 'the word "mill1" is given a spoken form twice', 11, 1),
        ("warning", 'the word "lathe" is in no rule, lexicon or filler: its spoken form is never used', 12, 11),
    ]


def test_pronounce_keeps_its_layout_and_comments():
    text = ('grammar g;\n\n// how they sound\npronounce "infeed" as "in feed";\n'
            'pronounce "outfeed" as phones "AW T F IY D";\n')
    source, diagnostics = parse(text, "g.cold")
    assert not diagnostics and source is not None
    assert format_source(source) == text
    squeezed, _ = parse('grammar g; pronounce   "infeed"  as\n phones "IH N F IY D" ;', "g.cold")
    assert squeezed is not None and 'pronounce "infeed" as phones "IH N F IY D";' in format_source(squeezed)


def test_a_spoken_form_needs_as_and_a_text(tmp_path):
    found = diagnose(tmp_path, GRAMMAR + 'pronounce "infeed" "in feed";\n')
    assert len(found) == 1 and found[0][0] == "error" and found[0][2:] == (6, 20)
