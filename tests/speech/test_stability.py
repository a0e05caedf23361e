"""The stability rule over scripted partial hypotheses: when a word may go to the dialog, in which order,
what happens when the recogniser changes its mind, and the confidence estimate of an early word."""

from __future__ import annotations

import pytest

from coldrt.speech.stability import HeardWord, WordStability


def hypothesis(*words: str, now: int) -> tuple[HeardWord, ...]:
    """Words of 10 frames each from frame 0; the last one is still being spoken at frame ``now`` unless
    it is followed by silence (a word written with a trailing '.')."""
    heard = []
    for index, word in enumerate(words):
        last = index + 1 == len(words)
        text = word.rstrip(".")
        ended = not last or word.endswith(".")
        heard.append(HeardWord(text, 10 * index, now if last and not ended else 10 * index + 9, ended))
    return tuple(heard)


def given_texts(stable) -> list[str]:
    return [s.word.text for s in stable]


def test_a_word_still_being_spoken_is_never_given():
    rule = WordStability(stable_frames=5)
    for frame in range(3, 60, 3):
        assert rule.update(hypothesis("take", now=frame), frame) == []


def test_an_ended_word_is_given_once_it_has_stayed_for_the_stable_time():
    rule = WordStability(stable_frames=6)
    assert rule.update(hypothesis("take", now=9), 9) == []
    assert rule.update(hypothesis("take", "a", now=12), 12) == []  # "take" ended at frame 12
    assert rule.update(hypothesis("take", "a", now=15), 15) == []
    assert given_texts(rule.update(hypothesis("take", "a", now=18), 18)) == ["take"]
    assert rule.update(hypothesis("take", "a", now=21), 21) == []  # given once


def test_with_no_stable_time_a_word_is_given_as_soon_as_it_ends():
    rule = WordStability(stable_frames=0)
    assert given_texts(rule.update(hypothesis("take", "a", now=12), 12)) == ["take"]


def test_a_change_earlier_in_the_hypothesis_restarts_the_words_after_it():
    rule = WordStability(stable_frames=6)
    rule.update(hypothesis("pick", "up", "the", now=25), 25)  # nothing yet: no word has stayed 6 frames
    assert rule.update(hypothesis("take", "a", "part", now=28), 28) == []  # the first word changed
    assert rule.update(hypothesis("take", "a", "part", now=31), 31) == []
    assert given_texts(rule.update(hypothesis("take", "a", "part", now=34), 34)) == ["take", "a"]


def test_words_are_given_in_order_only():
    rule = WordStability(stable_frames=6)
    rule.update(hypothesis("take", "a", "part", "from", now=35), 35)
    # the second word wavers: its timer and those of the words after it restart, "part" too
    assert rule.update(hypothesis("take", "the", "part", "from", now=38), 38) == []
    assert given_texts(rule.update(hypothesis("take", "the", "part", "from", now=41), 41)) == ["take"]
    assert given_texts(rule.update(hypothesis("take", "the", "part", "from", now=44), 44)) == ["the", "part"]


def test_the_confidence_estimate_counts_how_often_an_ended_word_was_replaced():
    rule = WordStability(stable_frames=5)
    rule.update(hypothesis("pick", now=5), 5)
    rule.update(hypothesis("take", now=8), 8)  # candidates while the word is spoken: not counted
    rule.update(hypothesis("make.", now=9), 9)
    rule.update(hypothesis("take.", now=10), 10)  # reconsidered once ended: counted
    assert rule.update(hypothesis("take", "a", now=12), 12) == []
    stable = rule.update(hypothesis("take", "a", now=15), 15)
    assert [(s.word.text, s.confidence) for s in stable] == [("take", pytest.approx(1 / 2))]
    rule.update(hypothesis("take", "a", "part", now=30), 30)
    assert [s.confidence for s in rule.update(hypothesis("take", "a", "part", now=35), 35)] == [1.0]


def test_a_given_word_is_never_taken_back_and_the_words_after_it_follow_by_time():
    rule = WordStability(stable_frames=0)
    assert given_texts(rule.update(hypothesis("pick", "up", now=12), 12)) == ["pick"]
    # the recogniser now hears "take a": "pick" stays given; "a" (starting after "pick" did) is next
    assert given_texts(rule.update(hypothesis("take", "a", "part", now=25), 25)) == ["a"]
    assert rule.revised
    assert [w.text for w in rule.given] == ["pick", "a"]


def test_the_final_words_not_yet_given():
    rule = WordStability(stable_frames=0)
    rule.update(hypothesis("take", "a", now=12), 12)
    final = [(word, 0.9) for word in hypothesis("take", "a", "part.", now=30)]
    assert [(w.text, c) for w, c in rule.remaining(final)] == [("a", 0.9), ("part", 0.9)]
    assert not rule.revised


def test_a_final_hypothesis_that_disagrees_gives_what_follows_in_time():
    rule = WordStability(stable_frames=0)
    rule.update(hypothesis("pick", "up", "the", now=25), 25)  # "pick" and "up" given
    final = [(word, 0.8) for word in hypothesis("take", "a", "part.", now=30)]
    assert [w.text for w, _ in rule.remaining(final)] == ["part"]  # "part" starts after "up" (frame 10) did
    assert rule.revised


def test_the_estimates_of_the_last_hypothesis():
    rule = WordStability(stable_frames=100)
    rule.update(hypothesis("take", "the.", now=15), 15)
    rule.update(hypothesis("take", "a", now=18), 18)
    assert [(w.text, c) for w, c in rule.estimates()] == [("take", 1.0), ("a", 0.5)]


def test_a_final_word_that_replaces_the_last_partial_one_counts_as_a_change():
    rule = WordStability(stable_frames=100)
    rule.update(hypothesis("take", "a", "part", now=25), 25)
    final = hypothesis("take", "the", "part.", now=30)
    assert [(w.text, c) for w, c in rule.estimates(final)] == [("take", 1.0), ("the", 0.5), ("part", 1.0)]


def test_a_negative_stable_time_is_refused():
    with pytest.raises(ValueError):
        WordStability(stable_frames=-1)
