"""Counts no cell can make are questions, not plans: one job's count or all jobs' counts together past
the limit of one task, and a spoken number longer than any count (issue 18: "make 100000" planned on
the server's event loop, "make 4294967296" ran the demo out of memory)."""

import pytest

from coldrt.cold.events import Word
from coldrt.dialog.dialog import DialogSession, Status
from coldrt.limits import MAX_NUMBER_DIGITS, MAX_PARTS_PER_TASK


def _said(grammar, cell, text: str):
    session = DialogSession(grammar, cell=cell)
    updates = [session.feed(Word(word, float(index))) for index, word in enumerate(text.split())]
    return updates, session.end()


@pytest.mark.parametrize("count", [MAX_PARTS_PER_TASK + 1, 4294967296])
def test_a_count_past_the_limit_is_asked_again_and_says_the_limit(example_grammars, parallel_cell, count):
    _, update = _said(example_grammars["machine_tending"].COMPILED, parallel_cell,
                      f"make {count} of type a on the lathe")
    assert update.status == Status.NEEDS_ANSWER
    assert update.question.text == (f"Job 1: {count:,} parts is more than one task may have "
                                    f"({MAX_PARTS_PER_TASK:,}). How many parts should I make?")


def test_counts_within_the_limit_each_but_not_together_are_asked_about(example_grammars, parallel_cell):
    half = MAX_PARTS_PER_TASK // 2 + 1
    _, update = _said(example_grammars["machine_tending"].COMPILED, parallel_cell,
                      f"make {half} of type a on the lathe and {half} of type b on the lathe")
    assert update.question.text.startswith(f"Job 2: {2 * half:,} parts in all is more than one task may have")


def test_a_count_at_the_limit_is_confirmed(example_grammars, parallel_cell):
    _, update = _said(example_grammars["machine_tending"].COMPILED, parallel_cell,
                      f"make {MAX_PARTS_PER_TASK} of type a on the lathe")
    assert update.question.text.startswith(f"I will make {MAX_PARTS_PER_TASK} parts of type A")


def test_a_number_longer_than_any_count_is_rejected_and_named(example_grammars, parallel_cell):
    digits = "9" * (MAX_NUMBER_DIGITS + 1)
    updates, update = _said(example_grammars["machine_tending"].COMPILED, parallel_cell,
                            f"make {digits} of type a on the lathe")
    assert f"A number of {MAX_NUMBER_DIGITS + 1} digits is longer than any this session takes" in updates[1].message
    assert update.status == Status.NEEDS_ANSWER  # the count is asked for, the digits are not understood
    assert digits in update.ignored
