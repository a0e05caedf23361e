"""Loading the decoder's grammar (FSG text or JSGF) and its mistakes, and a hand-written grammar
decoding a bundled recording through the streaming recogniser."""

from __future__ import annotations

import pytest
from support.paths import EXAMPLES

from coldrt.speech.audio import audio_chunks, read_wav
from coldrt.speech.decoder import jsgf_words, load_decoder, read_fsg_text
from coldrt.speech.recogniser import SpeechRecogniser

PICK_JSGF = """#JSGF V1.0;
grammar pick;
// a comment with words that are not words: zyxxy
public <utterance> = /3/ (pick [up] | take) the [<color>] <noun> {tag} | /1/ yes;
<color> = red | blue | green;
<noun> = box | ball | cup;
"""

PICK_FSG = """FSG_BEGIN pick
NUM_STATES 5
START_STATE 0
FINAL_STATE 4
# pick (up) the blue box
TRANSITION 0 1 1.0 pick
TRANSITION 1 2 0.5 up
TRANSITION 1 2 0.5
TRANSITION 2 3 1.0 the
TRANSITION 3 3 0.5 blue
TRANSITION 3 4 0.5 box
FSG_END
"""


def test_the_words_of_a_jsgf_grammar():
    assert jsgf_words(PICK_JSGF) == {"pick", "up", "take", "the", "yes", "red", "blue", "green", "box", "ball", "cup"}


def test_fsg_text_is_read_with_its_null_transitions():
    automaton = read_fsg_text(PICK_FSG)
    assert (automaton.name, automaton.start, automaton.final) == ("pick", 0, 4)
    assert (1, 2, 0.5) in automaton.transitions
    assert automaton.words == {"pick", "up", "the", "blue", "box"}


def test_a_bad_fsg_line_is_named():
    with pytest.raises(ValueError, match=r"line 2 of the FSG grammar \('TRANSITION 0 x 1.0 pick'\)"):
        read_fsg_text("FSG_BEGIN g\nTRANSITION 0 x 1.0 pick\nFSG_END\n")
    with pytest.raises(ValueError, match="no START_STATE"):
        read_fsg_text("FSG_BEGIN g\nFINAL_STATE 1\nFSG_END\n")


def test_a_word_without_pronunciation_is_refused_unless_the_grammar_gives_one():
    grammar = "#JSGF V1.0;\ngrammar g;\npublic <utterance> = pick the zorbit;\n"
    with pytest.raises(ValueError, match="words with no pronunciation: zorbit"):
        load_decoder(jsgf=grammar)
    decoder = load_decoder(jsgf=grammar, pronunciations=[("zorbit", "Z AO R B IH T")])
    assert decoder.lookup_word("zorbit") == "Z AO R B IH T"


def test_a_jsgf_that_does_not_parse_is_refused():
    with pytest.raises(ValueError, match="cannot load the speech grammar"):
        load_decoder(jsgf="#JSGF V1.0;\ngrammar g;\npublic <utterance> = pick (the box;\n")


@pytest.mark.parametrize("grammar", [{"jsgf": PICK_JSGF}, {"fsg": PICK_FSG}], ids=["jsgf", "fsg"])
def test_a_hand_written_grammar_decodes_a_recording(grammar):
    recogniser = SpeechRecogniser.from_grammar_text(**grammar)
    audio = read_wav(EXAMPLES / "speech" / "pick_up_the_blue_box.wav")
    recogniser.start(0.0)
    words = [word for chunk in audio_chunks(audio) for word in recogniser.feed(chunk)] + recogniser.finish()
    assert [w.text for w in words] == ["pick", "up", "the", "blue", "box"]
    assert recogniser.clock == pytest.approx(audio.duration)
