"""The streaming recogniser: 16 kHz PCM in, word events out, as soon as each word is stable.

pocketsphinx decodes under the grammar's speech grammar (what the dialog can take, and nothing else),
with the pronunciations coldc resolved at build time and a cell's machine and location names added.
Audio goes through pocketsphinx's voice activity detector frame by frame: an utterance opens when
speech starts (with a little of the audio before it, so the decoder hears the onset) and closes after
a pause, or at ``finish()``. While it is open its audio is decoded (near-silence held back, the first
utterance's first second used to measure the channel first), and after each piece the partial
hypothesis goes through the stability rule (coldrt.speech.stability); at its close the final
hypothesis gives the words not yet handed over. docs/speech.md ("The recogniser") says why each
measure is there and what was measured.
"""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy
import pocketsphinx

from coldrt.cold.compiled import CompiledGrammar
from coldrt.cold.events import Word
from coldrt.speech.audio import SAMPLE_RATE
from coldrt.speech.cell_names import speech_grammar_for_names
from coldrt.speech.decoder import load_decoder
from coldrt.speech.dictionary import PronouncingDictionary
from coldrt.speech.stability import HeardWord, WordStability

DEFAULT_STABLE_SECONDS = 0.05  # measured trade-off of latency against words given wrong: docs/speech.md
DEFAULT_PAUSE_SECONDS = 0.5  # this much non-speech ends an utterance
ONSET_SECONDS = 0.09  # this much speech in a row starts one
PRE_ROLL_SECONDS = 0.3  # audio before the onset given to the decoder with it
HANGOVER_SECONDS = 0.06  # near-silence decoded after sound; more is held back until sound resumes, and
# dropped if the utterance ends first: in the near-silence after its last word the decoder hears made-up words
QUIET_SHARE = 0.01  # a frame under this share of the utterance's loudest (-40 dB) is near-silence
LONGEST_UTTERANCE_SECONDS = 30.0  # an utterance is closed after this much audio, pause or not
PRIMING_SECONDS = 1.0  # speech the first utterance's channel is measured on before it is decoded (see _prime)
NOISE_FLOOR = 8.0  # standard deviation (of ±32768) of the faint noise the decoder hears under the audio (-72 dB)
_ALTERNATIVE = re.compile(r"\(\d+\)$")  # pocketsphinx's mark of a word's second, third... pronunciation


@dataclass
class _Utterance:
    """The utterance being decoded: where it started on the audio clock and its stability state."""

    start: float
    stability: WordStability
    frames: int = 0  # voice-detector frames taken in it
    priming: list[bytes] | None = None  # the audio held back while the channel is measured (see _prime)
    held: list[bytes] = field(default_factory=list)  # non-speech beyond the hangover, not decoded yet
    loudest: float = 0.0  # the mean absolute sample of its loudest frame
    hushed: int = 0  # frames of near-silence in a row
    given_until: float = 0.0  # the end of the last word handed over (audio clock)


class SpeechRecogniser:
    """Words of one words modality out of streamed 16-bit PCM, under the grammar's speech grammar."""

    def __init__(self, grammar: CompiledGrammar, *, modality: str | None = None,
                 names: Iterable[tuple[str, str]] = (), stable_seconds: float = DEFAULT_STABLE_SECONDS,
                 pause_seconds: float = DEFAULT_PAUSE_SECONDS):
        spec = grammar.description.speech_grammar(modality)
        cell = speech_grammar_for_names(spec, names, PronouncingDictionary.bundled())
        self.unpronounceable: tuple[str, ...] = cell.unpronounceable
        decoder = load_decoder(jsgf=cell.jsgf, fsg=cell.fsg, pronunciations=cell.pronunciations)
        self._configure(decoder, spec.modality, stable_seconds, pause_seconds)

    @classmethod
    def from_grammar_text(cls, *, jsgf: str = "", fsg: str = "", pronunciations: Iterable[tuple[str, str]] = (),
                          modality: str = "speech", stable_seconds: float = DEFAULT_STABLE_SECONDS,
                          pause_seconds: float = DEFAULT_PAUSE_SECONDS) -> SpeechRecogniser:
        """A recogniser under a grammar given as text: FSG text if ``fsg``, else JSGF (its public rule is
        the start), e.g. one written by hand."""
        recogniser = cls.__new__(cls)
        recogniser.unpronounceable = ()
        decoder = load_decoder(jsgf=jsgf, fsg=fsg, pronunciations=pronunciations)
        recogniser._configure(decoder, modality, stable_seconds, pause_seconds)
        return recogniser

    def _configure(self, decoder: pocketsphinx.Decoder, modality: str, stable_seconds: float,
                   pause_seconds: float) -> None:
        if stable_seconds < 0 or pause_seconds <= 0:
            raise ValueError(f"stable_seconds must be ≥ 0 and pause_seconds > 0, not {stable_seconds}, {pause_seconds}")
        self.modality = modality
        self._decoder = decoder
        self._frame_rate = int(decoder.config["frate"])  # decoder frames a second (100)
        self._stable_frames = round(stable_seconds * self._frame_rate)
        self._vad = pocketsphinx.Vad(sample_rate=SAMPLE_RATE)
        self.frame_bytes: int = self._vad.frame_bytes  # the voice detector's frame (30 ms), in bytes
        frame_seconds = self._vad.frame_length
        self._onset_frames = max(1, round(ONSET_SECONDS / frame_seconds))
        self._pause_frames = max(1, round(pause_seconds / frame_seconds))
        self._longest_frames = round(LONGEST_UTTERANCE_SECONDS / frame_seconds)
        self._hangover_frames = round(HANGOVER_SECONDS / frame_seconds)
        self.revisions = 0  # utterances whose final hypothesis disagreed with words already handed over
        self.unfinished = 0  # utterances no path of the grammar could end (their words: the best path so far)
        self.last_utterance: tuple[Word, ...] = ()  # the final hypothesis of the last utterance
        self._utterance: _Utterance | None = None
        self._primed = False  # whether the decoder's cepstral mean has been measured on this stream's speech
        self._priming_bytes = round(PRIMING_SECONDS * SAMPLE_RATE) * 2
        self.start()

    # --- the stream ----------------------------------------------------------------------------------

    def start(self, at: float = 0.0) -> None:
        """A new stretch of audio whose first sample is at audio-clock time ``at`` seconds (an open
        utterance is dropped: call finish() first to keep its words)."""
        if self._utterance is not None and self._utterance.priming is None:
            self._decoder.end_utt()
        self._origin = at
        self._noise = numpy.random.default_rng(0)  # the same floor for the same audio: decoding is repeatable
        self._samples = 0  # samples taken since start()
        self._pending = b""  # bytes not yet making a whole voice-detector frame
        self._before: deque[bytes] = deque(maxlen=max(1, round(PRE_ROLL_SECONDS * SAMPLE_RATE * 2 / self.frame_bytes)))
        self._speech_run = 0  # voice frames in a row
        self._quiet_run = 0  # non-voice frames in a row within an utterance
        self._utterance = None

    @property
    def clock(self) -> float:
        """The audio-clock time of the end of the last sample fed."""
        return self._origin + self._samples / SAMPLE_RATE

    @property
    def in_speech(self) -> bool:
        """Whether an utterance is open (speech started and no pause has closed it yet)."""
        return self._utterance is not None

    def feed(self, pcm: bytes) -> list[Word]:
        """Take 16-bit little-endian mono PCM of any length; the words that became stable, in order.

        A piece spanning a pause may hold the end of one utterance and the start of the next; to act
        on each utterance's end, feed pieces of at most ``frame_bytes`` and watch ``in_speech``."""
        data = self._pending + pcm
        whole = len(data) - len(data) % self.frame_bytes
        self._pending = data[whole:]
        words: list[Word] = []
        decoded = False
        for first in range(0, whole, self.frame_bytes):
            frame = data[first:first + self.frame_bytes]
            self._samples += len(frame) // 2
            decoded = self._take_frame(frame, words) or decoded
        if decoded and self._utterance is not None:
            words += self._stable_words()
        return words

    def finish(self) -> list[Word]:
        """End the stream: the words of the open utterance not yet given (what is left of its final
        hypothesis). The clock goes on from where it is."""
        utterance = self._utterance
        if self._pending and utterance is not None and not utterance.held:  # (after held audio it is dropped too)
            self._decode(utterance, self._pending[: len(self._pending) - len(self._pending) % 2])
        self._samples += len(self._pending) // 2
        self._pending = b""
        return self._close() if utterance is not None else []

    # --- voice activity -------------------------------------------------------------------------------

    def _take_frame(self, frame: bytes, words: list[Word]) -> bool:
        """Run one voice-detector frame through the endpointing; whether the hypothesis may have changed."""
        voiced = self._vad.is_speech(frame)
        utterance = self._utterance
        if utterance is None:
            self._before.append(frame)
            self._speech_run = self._speech_run + 1 if voiced else 0
            if self._speech_run >= self._onset_frames:
                self._open()
            return False
        utterance.frames += 1
        level = _level(frame)
        utterance.loudest = max(utterance.loudest, level)
        self._quiet_run = 0 if voiced else self._quiet_run + 1
        utterance.hushed = utterance.hushed + 1 if level < QUIET_SHARE * utterance.loudest else 0
        if self._quiet_run >= self._pause_frames or utterance.frames >= self._longest_frames:
            words += self._close()  # the near-silence held back is never decoded
            return False
        if utterance.hushed > self._hangover_frames:
            utterance.held.append(frame)  # decoded only if speech follows (see HANGOVER_SECONDS)
            return utterance.priming is None  # the near-silence has ended the last word heard
        decoded = self._decode(utterance, b"".join(utterance.held) + frame)
        utterance.held.clear()
        return decoded

    def _open(self) -> None:
        before = b"".join(self._before)
        start = self.clock - len(before) / 2 / SAMPLE_RATE
        self._utterance = _Utterance(start, WordStability(self._stable_frames), len(before) // self.frame_bytes,
                                     loudest=max(_level(frame) for frame in self._before))
        self._quiet_run = 0
        if self._primed:
            self._decoder.start_utt()
        else:
            self._utterance.priming = []
        self._before.clear()
        self._decode(self._utterance, before)

    def _decode(self, utterance: _Utterance, pcm: bytes) -> bool:
        """Give the decoder ``pcm`` of the open utterance (or hold it back while priming); whether it decoded."""
        floored = self._with_floor(pcm)
        if utterance.priming is None:
            self._decoder.process_raw(floored)
            return True
        utterance.priming.append(floored)
        if sum(len(piece) for piece in utterance.priming) < self._priming_bytes:
            return False
        self._prime(utterance)
        return True

    def _prime(self, utterance: _Utterance) -> None:
        """Measure the channel on the first utterance's speech, then decode it.

        The acoustic model's features are cepstra minus their running mean (the channel: microphone,
        level, voice). pocketsphinx starts from a generic mean and adapts while it decodes, so a first
        utterance is decoded with the wrong mean and its first words are often wrong. Its first second
        is therefore run through the feature extraction alone (no search) and the mean updated from it,
        before the search starts over on the same audio; later utterances begin with the mean adapted."""
        assert utterance.priming is not None
        audio = b"".join(utterance.priming)
        utterance.priming = None
        self._decoder.start_utt()
        self._decoder.process_raw(audio, no_search=True)
        self._decoder.end_utt()
        self._decoder.get_cmn(True)
        self._primed = True
        self._decoder.start_utt()
        self._decoder.process_raw(audio)

    def _with_floor(self, pcm: bytes) -> bytes:
        """``pcm`` with a faint noise floor: digital silence (runs of exact zeros, as synthesised audio and
        some browsers give) makes the acoustic model's features degenerate, and the decoder hears words in it."""
        samples = numpy.frombuffer(pcm, dtype="<i2").astype(numpy.float64)
        samples += self._noise.normal(0.0, NOISE_FLOOR, len(samples))
        return numpy.clip(numpy.rint(samples), -32768, 32767).astype("<i2").tobytes()

    # --- words ----------------------------------------------------------------------------------------

    def _stable_words(self) -> list[Word]:
        utterance = self._utterance
        assert utterance is not None
        hushed = utterance.hushed > self._hangover_frames
        heard = _heard(self._decoder, last_ended=hushed)
        stable = utterance.stability.update(heard, round((self.clock - utterance.start) * self._frame_rate))
        return [self._given(utterance, s.word, s.confidence) for s in stable]

    def _close(self) -> list[Word]:
        """End the utterance: the final hypothesis's words after those given (see docs/speech.md)."""
        utterance = self._utterance
        assert utterance is not None
        if utterance.priming is not None:  # an utterance shorter than the priming
            self._prime(utterance)
        words = self._stable_words()
        self._utterance = None
        self._speech_run = 0
        self._decoder.end_utt()
        segmentation = _final(self._decoder)
        if segmentation is None:  # no path reached the grammar's end (the command is unfinished)
            self.unfinished += 1
        final = utterance.stability.estimates(segmentation)  # None: the best path so far
        self.last_utterance = tuple(self._word(utterance, heard, confidence) for heard, confidence in final)
        rest = utterance.stability.remaining(final)
        self.revisions += utterance.stability.revised
        return words + [self._given(utterance, heard, confidence) for heard, confidence in rest]

    def _given(self, utterance: _Utterance, heard: HeardWord, confidence: float) -> Word:
        """A word handed over: it starts no earlier than the one before it ended (their times come from
        partial segmentations made at different moments, which may disagree by a frame or two)."""
        word = self._word(utterance, heard, confidence)
        start = max(word.start, utterance.given_until)
        utterance.given_until = max(word.finish, start)
        return Word(word.text, start, utterance.given_until, word.confidence, word.modality)

    def _word(self, utterance: _Utterance, heard: HeardWord, confidence: float) -> Word:
        return Word(heard.text, utterance.start + heard.first_frame / self._frame_rate,
                    utterance.start + (heard.last_frame + 1) / self._frame_rate, confidence, self.modality)


def _level(frame: bytes) -> float:
    return float(numpy.abs(numpy.frombuffer(frame, dtype="<i2").astype(numpy.float64)).mean())


def _heard(decoder: pocketsphinx.Decoder, *, last_ended: bool) -> tuple[HeardWord, ...]:
    """The words of the decoder's current segmentation, without fillers and null transitions; a word
    has ended when a segment follows it (or, ``last_ended``, near-silence follows the last)."""
    segments = [s for s in decoder.seg() or () if s.word != "(NULL)"]
    return tuple(HeardWord(_ALTERNATIVE.sub("", s.word), s.start_frame, s.end_frame,
                           last_ended or index + 1 < len(segments))
                 for index, s in enumerate(segments) if not _is_filler(s.word))


def _final(decoder: pocketsphinx.Decoder) -> tuple[HeardWord, ...] | None:
    """The words of the final segmentation; None if no path of the grammar reached its end."""
    segments = decoder.seg()
    if segments is None:
        return None
    return tuple(HeardWord(_ALTERNATIVE.sub("", s.word), s.start_frame, s.end_frame, True)
                 for s in segments if s.word != "(NULL)" and not _is_filler(s.word))


def _is_filler(word: str) -> bool:
    """pocketsphinx's silence, sentence marks and noise words (<sil>, <s>, </s>, [NOISE], ++UM++)."""
    return word.startswith(("<", "[", "+"))

