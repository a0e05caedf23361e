"""An utterance as long as the session takes: a right-recursive chain (how the example grammars chain the
pieces of a job) nests as deep as it is long, and neither the look-ahead nor the evaluation may recurse
that deep; past the limit a word is rejected and says why, and the command stays as it was."""

import pytest
from support.modules import import_module_file

from coldc.codegen.grammar_module import build_grammar
from coldrt.cold.events import Word
from coldrt.cold.session import ParseStatus, Session
from coldrt.limits import MAX_UTTERANCE_EVENTS

GRAMMAR = """\
grammar chains;
start chain;
modality speech : words;

rule chain = "part" chain:rest? => {count: (rest.count ?? 0) + 1};
"""


@pytest.fixture(scope="module")
def chains(tmp_path_factory):
    folder = tmp_path_factory.mktemp("chains")
    source = folder / "chains.cold"
    source.write_text(GRAMMAR)
    return import_module_file(build_grammar(str(source), str(folder)).module).COMPILED


def test_a_chain_as_long_as_an_utterance_may_be_is_evaluated_to_its_last_word(chains):
    session = Session(chains)
    for index in range(MAX_UTTERANCE_EVENTS):
        update = session.feed(Word("part", float(index)))
    assert update.status == ParseStatus.COMPLETE
    assert update.frame["count"] == MAX_UTTERANCE_EVENTS


def test_a_word_past_the_limit_is_rejected_with_the_limit_and_the_command_kept(chains):
    session = Session(chains)
    for index in range(MAX_UTTERANCE_EVENTS):
        session.feed(Word("part", float(index)))
    update = session.feed(Word("part", float(MAX_UTTERANCE_EVENTS)))
    assert update.status == ParseStatus.REJECTED
    assert f"at most {MAX_UTTERANCE_EVENTS} words" in update.message
    assert session.current().frame["count"] == MAX_UTTERANCE_EVENTS
    assert len(session.events) == MAX_UTTERANCE_EVENTS
