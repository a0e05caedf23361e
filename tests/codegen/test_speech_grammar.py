"""The speech recogniser's grammar of the example grammars: what it hears is what the dialog takes.

Acceptance of the JSGF text is checked with tests/support/jsgf.py (independent of coldc), acceptance of
the automaton the recogniser loads with pocketsphinx's own FSG (``FsgModel.accept``)."""

from __future__ import annotations

import os
import random
from pathlib import Path

import pocketsphinx
import pytest
from support.jsgf import Jsgf
from support.paths import EXAMPLES

from coldc.codegen.grammar_module import build_grammar
from coldc.corpus import load_corpus
from coldrt.cold.events import Gesture, Word
from coldrt.cold.meaning import Target
from coldrt.cold.session import ParseStatus
from coldrt.cold.vocabulary import TokenKind
from coldrt.dialog.dialog import DialogSession, Status
from coldrt.dialog.session_file import load_session, play, read_typed
from coldrt.speech.cell_names import speech_grammar_for_names
from coldrt.speech.dictionary import PronouncingDictionary, number_words

SESSIONS = sorted((EXAMPLES / "sessions").glob("*.session"))


@pytest.fixture(scope="module")
def heard(example_grammars, tmp_path_factory):
    """Per grammar: its JSGF read back, and pocketsphinx's automaton of what the recogniser loads."""
    decoder = pocketsphinx.Decoder(lm=None, logfn=os.devnull)
    folder = tmp_path_factory.mktemp("fsg")
    grammars = {}
    for name, module in example_grammars.items():
        spec = module.GRAMMAR.speech_grammar()
        loaded = speech_grammar_for_names(spec, (), PronouncingDictionary.bundled())
        (folder / f"{name}.fsg").write_text(loaded.fsg, encoding="ascii")
        grammars[name] = (Jsgf(spec.jsgf), decoder.read_fsg(str(folder / f"{name}.fsg")))
    return grammars


def _taken(session: DialogSession, steps) -> list[list[str]]:
    """The words of each utterance the dialog took, in the order said, digits as they are spoken:
    words it rejected, the ones an undo took back and the ones it left out at the end of the utterance
    are not among them; nor is an utterance the dialog ends incomplete (a command broken off by a pause,
    which a grammar of whole turns does not hear)."""
    utterances: list[list[str]] = []
    said: list[Word] = []
    for step in steps:
        if step.spoken is not None:  # a recording: the recogniser hears only what its grammar says
            continue
        update = play(session, step)
        if step.action == "undo" and said:
            said.pop()
        elif isinstance(step.event, Word) and update.status is not Status.REJECTED:
            said.append(step.event)
        elif step.action == "end":
            left_out = next((note for note in update.notes if note.startswith("(left out '")), None)
            words = [spoken for word in sorted(said, key=lambda word: word.start)
                     for spoken in (number_words(word.text) if word.text.isdigit() else word.text.lower()).split()]
            if left_out is not None:
                words = words[:len(words) - sum(1 for w in left_out.split("'")[1].split() if not w.startswith("@"))]
            if update.status is not Status.INCOMPLETE:
                utterances.append(words)
            said = []
    return utterances


def _sessions(example_grammars, table_scene, parallel_cell):
    for path in SESSIONS:
        name = "pick_and_place" if path.name.startswith("pick_and_place") else "machine_tending"
        module = example_grammars[name]
        session = DialogSession(module.COMPILED, scene=table_scene if name == "pick_and_place" else None,
                                cell=parallel_cell if name == "machine_tending" else None)
        yield path.name, name, _taken(session, load_session(path, module.GRAMMAR, table_scene, parallel_cell))


def _corpus(example_grammars, table_scene, parallel_cell):
    for name in example_grammars:
        corpus = load_corpus(EXAMPLES / "corpus" / f"{name}.toml")
        module = example_grammars[name]
        for phrasing in corpus.phrasings:
            session = DialogSession(module.COMPILED, scene=table_scene if name == "pick_and_place" else None,
                                    cell=parallel_cell if name == "machine_tending" else None)
            steps, time = [], 0.0
            for turn in phrasing.turns:
                steps += [*read_typed(turn, time, module.GRAMMAR, table_scene, cell=parallel_cell),
                          *read_typed("end", time, module.GRAMMAR)]
                time += 30.0
            yield phrasing.text, name, _taken(session, steps)


def test_every_session_and_corpus_utterance_is_heard(example_grammars, table_scene, parallel_cell, heard):
    checked, missed = 0, []
    for where, name, utterances in [*_sessions(example_grammars, table_scene, parallel_cell),
                                    *_corpus(example_grammars, table_scene, parallel_cell)]:
        jsgf, fsg = heard[name]
        for words in utterances:
            checked += 1
            if not jsgf.accepts(words) or not fsg.accept(" ".join(words)):
                missed.append(f"{where}: {' '.join(words)!r} (jsgf {jsgf.accepts(words)})")
    assert checked > 150 and not missed, "\n".join(missed)


def test_sentences_of_the_speech_grammar_parse(example_grammars, heard):
    """200 random sentences of each turn parse with no word rejected, and the recogniser's automaton
    takes them too, also with fillers among them. (Only without: a filler whose first word the grammar
    has, "can you" before the noun "can", is heard where the parser takes that word.)"""
    rng = random.Random(14)
    for name, module in example_grammars.items():
        jsgf, fsg = heard[name]
        entries = module.GRAMMAR.entry_rules  # the start rule, then the answers, as <turn> lists them
        turns = dict(zip(entries, (option.items[0].value for option in jsgf.rules["turn"].items), strict=True))
        walked = 0
        while walked < 200:
            rule = rng.choice(entries)
            words = jsgf.sentence(turns[rule], rng, skip=frozenset({"fillers"}))
            with_fillers = jsgf.sentence(turns[rule], rng)
            if words is None or with_fillers is None:
                continue
            assert fsg.accept(" ".join(with_fillers)), (name, rule, with_fillers)
            walked += 1
            session = module.Session(None if rule == module.GRAMMAR.start else rule)
            rejected = [word for at, word in enumerate(words) if not _takes(session, module.GRAMMAR, word, at)]
            assert not rejected, (name, rule, " ".join(words), rejected)
            assert fsg.accept(" ".join(words)), (name, rule, words)


def _takes(session, grammar, word: str, at: int) -> bool:
    """Whether the parser session takes the word, after a gesture where the path has one (the speech
    grammar leaves gestures out: a gesture is another modality)."""
    if session.feed(Word(word, at)).status is not ParseStatus.REJECTED:
        return True
    for modality in grammar.modalities:
        for kind in modality.values if modality.kind is TokenKind.GESTURE else ():
            if session.feed(Gesture(modality.name, Target(kind, "x"), at - 0.1)).status is ParseStatus.REJECTED:
                continue
            if session.feed(Word(word, at)).status is not ParseStatus.REJECTED:
                return True
            session.undo()
    return False


def test_utterances_with_markers_are_heard_alike(heard):
    """Turns with correction and abandon markers between them: the JSGF and the automaton agree."""
    rng = random.Random(7)
    for jsgf, fsg in heard.values():
        taken = 0
        while taken < 100:
            words = jsgf.sentence("utterance", rng)
            if words is not None:
                taken += 1
                assert jsgf.accepts(words) and fsg.accept(" ".join(words)), words
        assert jsgf.accepts("cancel") and fsg.accept("cancel")


def test_digits_are_written_not_spoken(heard):
    jsgf, fsg = heard["machine_tending"]
    assert jsgf.accepts("send twelve parts of type a to the lathe")
    assert not jsgf.accepts("send 12 parts of type a to the lathe")
    assert not fsg.accept("send 12 parts of type a to the lathe")


def test_words_the_grammar_does_not_say_are_not_heard(heard):
    jsgf, fsg = heard["pick_and_place"]
    for said in ("pick up the red", "red red", "pick up the banana", "put the ball in"):
        assert not jsgf.accepts(said) and not fsg.accept(said), said


def test_the_jsgf_names_each_rule_and_where_it_is(example_grammars):
    jsgf = example_grammars["machine_tending"].GRAMMAR.speech_grammar().jsgf
    assert "// rule job: machine_tending.cold:" in jsgf and "<job> = <opening>;" in jsgf
    assert "// lexicon source: machine_tending.cold:" in jsgf and "<source> = (feeder | in <fillers> belt" in jsgf
    assert "// lexicon number_word: common/numbers.cold:" in jsgf
    assert "public <utterance> = <fillers> [<confirmation>] (<said> [<abandon>] | <abandon>);" in jsgf


def test_build_writes_the_jsgf_beside_the_module_and_twice_the_same(tmp_path):
    source = str(EXAMPLES / "machine_tending.cold")
    first = build_grammar(source, str(tmp_path / "a")).module
    second = build_grammar(source, str(tmp_path / "b")).module
    jsgf = Path(first).with_name("machine_tending.speech.jsgf")
    assert jsgf.read_bytes() == Path(second).with_name("machine_tending.speech.jsgf").read_bytes()
    assert Path(first).read_bytes() == Path(second).read_bytes()
    assert jsgf.read_text(encoding="ascii").startswith("#JSGF V1.0;")


def test_the_words_the_dictionary_lacks_have_phones(example_grammars):
    spec = example_grammars["machine_tending"].GRAMMAR.speech_grammar()
    phones = dict(spec.pronunciations)
    assert phones["infeed"] == "IH N F IY D"  # pronounce "infeed" as "in feed";
    assert phones["mill2"] == "M IH L T UW"  # a name's words and numbers: "mill two"
    dictionary = PronouncingDictionary.bundled()
    assert all(word not in dictionary for word in phones) and "lathe" not in phones
    assert spec.name_rules == (("named_machine", "machine"),)
