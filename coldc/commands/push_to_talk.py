"""Push-to-talk for `coldc serve`: one page's utterances through a speech recogniser, on the session's clock.

The page sends ``talk`` when the person presses the button, binary frames of 16 kHz mono 16-bit
little-endian PCM while they hold it, and ``release`` once it has sent the last frame (docs/serve.md
§Speech). An utterance's audio clock is the dialog session's clock: its first sample is at the
session time the ``talk`` message was read, and sample n at that time + n / 16000 s, so a click on the
picture while "this machine" is being said falls into the grammar's fusion window as it did in
real time. The recogniser's silence detection may end an utterance before the release; so does the
length cap. Nothing grows with the audio but the recogniser's own utterance state, which the cap
bounds: a frame is at most one second, an utterance at most a minute.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum

from coldrt.cold.compiled import CompiledGrammar
from coldrt.cold.events import Word
from coldrt.speech.audio import SAMPLE_RATE
from coldrt.speech.recogniser import SpeechRecogniser

BYTES_PER_SAMPLE = 2
MAX_FRAME_BYTES = SAMPLE_RATE * BYTES_PER_SAMPLE  # one second of audio a frame (the page sends 100 ms)
MAX_UTTERANCE_SECONDS = 60


class AudioProblem(ValueError):
    """Audio the protocol does not allow (out of an utterance, a frame too long or cut in a sample)."""


class Microphone(Enum):
    """Where a page's push-to-talk is."""

    IDLE = "idle"  # no utterance: audio frames are a mistake
    LISTENING = "listening"  # between talk and release: audio goes to the recogniser
    CUT = "cut"  # the server ended the utterance (silence, the cap, reset): frames until the release are dropped


@dataclass(frozen=True)
class Spoken:
    """What a message of push-to-talk brought: the words now stable, and why the utterance ended (or None)."""

    words: tuple[Word, ...] = ()
    ended: str | None = None  # "released", "silence", "limit" or "reset"
    heard_any: bool = False  # whether the ended utterance had a word at all


class PushToTalk:
    """One page's microphone: a recogniser made at the first press (with the cell's or scene's names
    added to the grammar's name rules), then one utterance per press."""

    def __init__(self, grammar: CompiledGrammar, names: Iterable[tuple[str, str]] = ()):
        self.grammar = grammar
        self.names = tuple(names)
        self.state = Microphone.IDLE
        self._made: SpeechRecogniser | None = None
        self._samples = 0  # of the utterance being spoken
        self._words = 0  # heard in it

    def unavailable(self) -> str | None:
        """Why the grammar cannot be spoken (no words modality, a module built without its speech
        grammar), or None."""
        try:
            self.grammar.description.speech_grammar(None)
        except ValueError as problem:
            return str(problem)
        return None

    def press(self, at: float) -> tuple[str, ...]:
        """A new utterance starting at session time ``at``; the names the recogniser cannot say."""
        if self.state is Microphone.LISTENING:
            raise AudioProblem("already listening: release before talking again")
        if self._made is None:
            try:
                self._made = SpeechRecogniser(self.grammar, names=self.names)
            except ValueError as problem:  # no speech grammar (the page was told), or one that does not load
                raise AudioProblem(f"speech cannot be heard: {problem}") from None
        self._made.start(at)
        self.state, self._samples, self._words = Microphone.LISTENING, 0, 0
        return self._made.unpronounceable

    def audio(self, pcm: bytes) -> Spoken:
        """A frame of the utterance: the words that became stable, and the end that the recogniser's
        silence detection or the length cap made."""
        if self.state is Microphone.IDLE:
            raise AudioProblem("audio frames come only between a talk message and its release")
        if len(pcm) > MAX_FRAME_BYTES or len(pcm) % BYTES_PER_SAMPLE:
            raise AudioProblem(f"an audio frame is 16-bit samples (an even number of bytes), at most "
                               f"{MAX_FRAME_BYTES} bytes (one second), not {len(pcm)} bytes")
        if self.state is Microphone.CUT:
            return Spoken()  # sent before the page learnt of the end
        recogniser = self._recogniser
        room = (MAX_UTTERANCE_SECONDS * SAMPLE_RATE - self._samples) * BYTES_PER_SAMPLE
        words: list[Word] = []
        step = recogniser.frame_bytes  # so that the end of speech is seen at the frame it happens
        for first in range(0, min(len(pcm), room), step):
            was_speaking = recogniser.in_speech
            piece = pcm[first:min(first + step, room)]
            self._samples += len(piece) // BYTES_PER_SAMPLE
            words += recogniser.feed(piece)
            if was_speaking and not recogniser.in_speech:
                return self._cut(words, "silence")
        if len(pcm) > room:
            return self._cut(words, "limit")
        return self._spoken(words)

    def release(self) -> Spoken:
        """The page sent the utterance's last frame: the words of the final hypothesis not yet given."""
        if self.state is Microphone.IDLE:
            raise AudioProblem("release without a talk message before it")
        if self.state is Microphone.CUT:
            self.state = Microphone.IDLE
            return Spoken()
        spoken = self._cut([], "released")
        self.state = Microphone.IDLE
        return spoken

    def reset(self) -> Spoken:
        """The dialog started over: the utterance being spoken is dropped (its words would start the
        new command in its middle)."""
        if self.state is not Microphone.LISTENING:
            return Spoken()
        self._recogniser.finish()
        self.state = Microphone.CUT
        return Spoken(ended="reset", heard_any=self._words > 0)

    @property
    def _recogniser(self) -> SpeechRecogniser:
        assert self._made is not None, "press() makes the recogniser"
        return self._made

    def _cut(self, words: list[Word], reason: str) -> Spoken:
        spoken = self._spoken(words + self._recogniser.finish())
        self.state = Microphone.CUT
        return Spoken(spoken.words, reason, heard_any=self._words > 0)

    def _spoken(self, words: list[Word]) -> Spoken:
        self._words += len(words)
        return Spoken(tuple(words))


def starting_message(unpronounceable: tuple[str, ...]) -> str | None:
    """What the page says when listening starts: the names that cannot be said, if any."""
    if not unpronounceable:
        return None
    return f"the recogniser cannot say {', '.join(unpronounceable)}: point at them instead"


def ending_message(spoken: Spoken) -> str | None:
    """What the page says when an utterance ended: why, when it was not the release, and what to do."""
    if spoken.ended == "reset":
        return "Reset dropped the utterance being spoken; press again to speak"
    if not spoken.heard_any:
        return "nothing was heard that the grammar can take: speak closer to the microphone, or type"
    if spoken.ended == "silence":
        return "the utterance ended at a pause; press again to say more"
    if spoken.ended == "limit":
        return f"an utterance is at most {MAX_UTTERANCE_SECONDS} s of audio: listening stopped there; press again"
    return None
