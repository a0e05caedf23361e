"""A cell's names join the recogniser's name rules when a session starts; the fillers loop on every state."""

from __future__ import annotations

import os
from dataclasses import replace

import pocketsphinx
import pytest
from support.jsgf import Jsgf

from coldrt.speech.cell_names import names_of_cell, names_of_scene, speech_grammar_for_names
from coldrt.speech.dictionary import PronouncingDictionary


@pytest.fixture(scope="module")
def spec(example_grammars):
    return example_grammars["machine_tending"].GRAMMAR.speech_grammar()


def _fsg(text: str, tmp_path):
    path = tmp_path / "g.fsg"
    path.write_text(text, encoding="ascii")
    return pocketsphinx.Decoder(lm=None, logfn=os.devnull).read_fsg(str(path))


def test_the_names_of_a_cell_and_of_a_scene(parallel_cell, table_scene):
    names = names_of_cell(parallel_cell)
    assert ("machine", "mill1") in names and ("location", "mill1") in names and ("source", "IN") in names
    assert all(kind == "object" for kind, _ in names_of_scene(table_scene))
    assert len(names_of_scene(table_scene)) == len(table_scene.objects)


def test_a_name_the_grammar_lacks_is_heard_where_its_names_are(spec, tmp_path):
    grammar = speech_grammar_for_names(spec, [("machine", "mill4"), ("machine", "mill1"), ("location", "dock7")],
                                       PronouncingDictionary.bundled())
    assert "<named_machine> = (drill1 | drill2 | lathe1 | lathe2 | mill1 | mill2 | mill3 | mill4) <fillers>;" \
        in grammar.jsgf
    assert dict(grammar.pronunciations)["mill4"] == "M IH L F AO R"
    assert grammar.unpronounceable == ()
    assert "dock7" not in grammar.jsgf  # the grammar has no rule of location names
    said = "send ten parts of type a to mill4 then to the out belt"
    assert Jsgf(grammar.jsgf).accepts(said) and _fsg(grammar.fsg, tmp_path).accept(said)
    assert not Jsgf(spec.jsgf).accepts(said)
    assert _fsg(grammar.fsg, tmp_path).accept("the lathe no mill4")  # a repair may use it too


def test_a_name_without_phones_is_reported_not_added(spec):
    grammar = speech_grammar_for_names(spec, [("machine", "xqzzyv2"), ("machine", "Mill*7")],
                                       PronouncingDictionary.bundled())
    assert grammar.unpronounceable == ("Mill*7", "xqzzyv2")
    assert grammar.jsgf == spec.jsgf and "xqzzyv2" not in grammar.fsg


def test_fillers_loop_on_every_state(spec, tmp_path):
    fsg = _fsg(speech_grammar_for_names(spec, (), PronouncingDictionary.bundled()).fsg, tmp_path)
    assert fsg.accept("uh send ten please parts of type a thank you to the lathe um")
    assert not fsg.accept("send ten thank parts of type a to the lathe")  # "thank" alone is no filler
    assert not _fsg(spec.fsg, tmp_path).accept("uh send ten parts of type a to the lathe")  # added at start


def test_a_filler_that_begins_a_longer_one(tmp_path, spec):
    grammar = speech_grammar_for_names(replace(spec, fillers=("um", "um well", "uh")), (),
                                       PronouncingDictionary.bundled())
    fsg = _fsg(grammar.fsg, tmp_path)
    assert fsg.accept("um send um well ten parts of type a uh to the lathe um")
    assert not fsg.accept("send well ten parts of type a to the lathe")
