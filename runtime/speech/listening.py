"""Listening: streamed audio through the recogniser into a dialog session, utterance by utterance.

Each stable word goes to the session the moment the recogniser gives it, exactly as a typed word
would (``DialogSession.feed``), so the dialog's feedback arrives while the person is still speaking;
each pause the recogniser hears ends the utterance (``DialogSession.end``), so an instruction, a
pause and "yes" are two turns, as at the keyboard.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from coldrt.cold.events import Word
from coldrt.dialog.dialog import DialogSession, DialogUpdate
from coldrt.speech.recogniser import SpeechRecogniser


@dataclass(frozen=True)
class Heard:
    """One step of listening: a word and the dialog's update after it, or (event None) the end of an
    utterance and the dialog's turn."""

    event: Word | None
    update: DialogUpdate


def listen(session: DialogSession, recogniser: SpeechRecogniser, chunks: Iterable[bytes], *,
           at: float = 0.0) -> Iterator[Heard]:
    """Feed 16-bit PCM ``chunks`` (any sizes) whose first sample is at audio-clock time ``at`` through
    ``recogniser`` into ``session``; the words and utterance ends as they happen. The chunks are cut
    into the recogniser's voice-detector frames, so an utterance's end is seen where it happens even
    inside a long chunk; the last utterance ends with the chunks. An utterance in which no word was
    heard (a cough, a door) does not end anything: the dialog has nothing to take its turn on."""
    recogniser.start(at)
    step = recogniser.frame_bytes
    heard_words = 0  # in the utterance going on
    for chunk in chunks:
        for first in range(0, len(chunk), step):
            was_speaking = recogniser.in_speech
            words = recogniser.feed(chunk[first:first + step])
            yield from _heard(session, words)
            heard_words += len(words)
            if was_speaking and not recogniser.in_speech:
                if heard_words:
                    yield Heard(None, session.end())
                heard_words = 0
    words = recogniser.finish()
    yield from _heard(session, words)
    if heard_words + len(words):
        yield Heard(None, session.end())


def _heard(session: DialogSession, words: list[Word]) -> Iterator[Heard]:
    for word in words:
        yield Heard(word, session.feed(word))
