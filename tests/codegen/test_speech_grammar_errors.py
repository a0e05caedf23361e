"""What keeps a grammar's speech grammar from being built is a build error at the COLD text."""

from __future__ import annotations

import pytest
from support.modules import import_module_file

from coldc.codegen.grammar_module import build_grammar
from coldrt.diagnostics import DiagnosticError

HEADER = "grammar g;\nmodality speech : words;\nstart r;\n"


def _errors(tmp_path, text: str) -> list[tuple[str, int, int]]:
    path = tmp_path / "g.cold"
    path.write_text(HEADER + text, encoding="utf-8")
    with pytest.raises(DiagnosticError) as raised:
        build_grammar(str(path), str(tmp_path / "out"))
    return [(d.message, d.span.line, d.span.col) for d in raised.value.diagnostics if d.is_error]


def _spec(tmp_path, text: str):
    path = tmp_path / "g.cold"
    path.write_text(HEADER + text, encoding="utf-8")
    return import_module_file(build_grammar(str(path), str(tmp_path / "out")).module).GRAMMAR.speech_grammar()


def test_a_word_the_dictionary_lacks_needs_a_spoken_form(tmp_path):
    [(message, line, col)] = _errors(tmp_path, 'lexicon place { "feeder"; "infeed"; }\nrule r = "to" place;\n')
    assert (line, col) == (4, 27)
    assert 'cannot pronounce the word "infeed"' in message
    assert "'pronounce \"infeed\" as \"in feed\";' or 'pronounce \"infeed\" as phones \"...\";'" in message


def test_a_spoken_form_gives_the_word_its_phones(tmp_path):
    spec = _spec(tmp_path, 'pronounce "infeed" as "in feed";\npronounce "xq" as phones "K Y UW";\n'
                           'rule r = "to" ("infeed" | "xq" | "cnc4");\n')
    assert dict(spec.pronunciations) == {"infeed": "IH N F IY D", "xq": "K Y UW",
                                         "cnc4": "S IY EH N S IY F AO R", "erm": "ER M"}


def test_phones_the_acoustic_model_lacks_and_spoken_words_the_dictionary_lacks(tmp_path):
    found = _errors(tmp_path, 'pronounce "infeed" as phones "IH N PX IY D";\npronounce "outfeed" as "out feedz";\n'
                              'rule r = "infeed" | "outfeed";\n')
    assert [(line, col) for _, line, col in found] == [(4, 1), (5, 1)]
    assert found[0][0].startswith("the acoustic model has no phone PX; its phones: AA AE AH")
    assert "uses 'feedz', which the dictionary lacks too" in found[1][0]


def test_a_word_with_jsgf_characters_is_refused(tmp_path):
    [(message, line, col)] = _errors(tmp_path, 'rule r = "go" "<now>";\n')
    assert (line, col) == (4, 15) and "cannot be written in the speech recogniser's grammar" in message


def test_recursion_with_words_after_it_is_no_finite_state_grammar(tmp_path):
    found = _errors(tmp_path, 'rule r = "go" list;\nrule list = item "and" list "now" | item;\n'
                              'rule item = "red" | "blue";\n')
    assert found == [("the speech recogniser needs a finite-state grammar, but rule 'list' refers to itself here,"
                      " and words may follow (only a reference at the very end of an alternative may lead back);"
                      " write the repetition with * or +, or move the reference to the end", 5, 24)]


def test_right_recursion_and_repetition_are_finite_state(tmp_path):
    spec = _spec(tmp_path, 'rule r = "go" list;\nrule list = item "and" list | item+;\nrule item = "red" | "blue";\n')
    assert "<list> = <item> and <fillers> <list> | <item>+;" in spec.jsgf


def test_a_grammar_of_gestures_only_says_nothing(tmp_path):
    path = tmp_path / "g.cold"
    path.write_text("grammar g;\nmodality point : gesture(object);\nstart r;\nrule r = @point<object>;\n",
                    encoding="utf-8")
    grammar = import_module_file(build_grammar(str(path), str(tmp_path / "out")).module).GRAMMAR
    assert grammar.speech == ()
    with pytest.raises(ValueError, match="has no words modality"):
        grammar.speech_grammar()
