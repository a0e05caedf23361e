"""Speech under the bundled grammars: word error rate, tasks right, confirmed wrong tasks, speed.

The test set is taken from the corpus (examples/corpus/*.toml), not written for the recogniser: every
phrasing without pointing or digits whose expected task or command the typed dialog understands, then
evenly spaced ones of those (``--per-grammar``). Each is synthesised with espeak-ng
(examples/speech/synthesise.py) in every voice of VOICES, at the rates of RATES in turn (so each voice
is heard at each rate over the set), its turns 0.8 s apart, and each such recording is played once
clean and once with noise at 10 dB SNR (white, pink or babble — five other test recordings mixed —
in turn; seeded, so every run hears the same audio). The SNR is against the
speech's power over its voiced 20 ms frames (those within 30 dB of the loudest), not over the pauses.

Each recording goes through the speech recogniser in 0.1 s chunks into a fresh dialog session
(coldrt.speech.listening.listen), a pending confirmation is answered "yes" as the corpus does, and the
outcome is judged by coldc.corpus.judge, the corpus's own verdict. Printed per grammar and condition:

- WER: word edits (substituted, left out, added) over the words said, all turns together;
- task right: the share whose accepted instruction is exactly the expected one (coldc.corpus: understood);
- confirmed wrong: accepted instructions that differ from the expected one (must be 0);
- RTF: the seconds listen took (recognition and dialog) over the seconds of audio;
- latency p95: from a word's end in the audio to its Word event, in audio time (the audio clock when
  the event came out), over every word heard.

    .venv/bin/python benchmarks/speech.py [--quick] [--per-grammar N] [--failures]

``--quick``: 10 phrasings per grammar, each in one voice and rate (in turn) instead of all four voices.
Exits 1 when anything was confirmed wrong.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy

from coldc.api import compile_grammar, load_cell
from coldc.corpus import Corpus, Phrasing, Verdict, judge, load_corpus, replay
from coldrt.cold.compiled import CompiledGrammar
from coldrt.dialog.dialog import DialogSession
from coldrt.dialog.session_file import speech_recogniser
from coldrt.spatial.scene_file import load_scene
from coldrt.speech.audio import SAMPLE_RATE, Audio, audio_chunks
from coldrt.speech.listening import listen
from coldrt.speech.recogniser import SpeechRecogniser

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "examples" / "speech"))
from synthesise import speak  # noqa: E402  (the script beside the bundled recordings)

CORPORA = sorted((ROOT / "examples" / "corpus").glob("*.toml"))
VOICES = ("en-us", "en", "en-gb-scotland", "en-gb-x-rp")
RATES = (140, 175)
NOISES = ("white", "pink", "babble")
SNR_DB = 10.0
TURN_PAUSE = 0.8  # seconds of silence after each turn
LEAD = 0.3  # seconds of silence before the first
BABBLE_VOICES = 5  # recordings mixed into babble
TARGETS = "WER <= 5% clean, <= 15% noisy; task right >= 90% clean; confirmed wrong 0; RTF <= 0.2; latency p95 <= 0.3 s"


@dataclass(frozen=True)
class Listener:
    """What one corpus's phrasings are heard with: the grammar, each cell or the scene, and recognisers."""

    corpus: Corpus
    grammar: CompiledGrammar
    sessions: dict[str | None, DialogSession]  # a session per cell name (None: the scene), to make recognisers
    recognisers: dict[str | None, SpeechRecogniser]

    def session(self, phrasing: Phrasing) -> DialogSession:
        template = self.sessions[phrasing.cell]
        return DialogSession(self.grammar, cell=template.cell, scene=template.scene)


@dataclass(frozen=True)
class Case:
    """One recording of the test set."""

    listener: Listener
    phrasing: Phrasing
    voice: str
    rate: int
    noise: str | None
    samples: numpy.ndarray


@dataclass(frozen=True)
class Decoding:
    case: Case
    words: tuple[str, ...]
    verdict: Verdict
    got: str
    decode_seconds: float
    latencies: tuple[float, ...]

    @property
    def reference(self) -> tuple[str, ...]:
        return tuple(" ".join(self.case.phrasing.turns).split())


def open_listener(path: Path, scratch: str) -> Listener:
    corpus = load_corpus(path)
    grammar = compile_grammar(corpus.grammar, Path(scratch) / corpus.grammar.stem).compiled
    scene = load_scene(corpus.scene) if corpus.scene else None
    places = {name: load_cell(cell) for name, cell in corpus.cells.items()} if corpus.cells else {None: None}
    sessions = {name: DialogSession(grammar, cell=cell, scene=scene) for name, cell in places.items()}
    recognisers = {name: speech_recogniser(session) for name, session in sessions.items()}
    return Listener(corpus, grammar, sessions, recognisers)


def chosen_phrasings(listener: Listener, count: int) -> list[Phrasing]:
    """Evenly spaced phrasings among those the typed dialog understands, without pointing and without
    digits (typed forms: the speech grammar has the number words)."""
    usable = [p for p in listener.corpus.phrasings
              if p.outcome is not None and not any(mark in p.text for mark in "@0123456789")
              and replay(p, listener.grammar, cell=listener.sessions[p.cell].cell,
                         scene=listener.sessions[p.cell].scene).verdict is Verdict.UNDERSTOOD]
    if len(usable) <= count:
        return usable
    return [usable[index * len(usable) // count] for index in range(count)]


def recording(phrasing: Phrasing, voice: str, rate: int) -> numpy.ndarray:
    silence = numpy.zeros(round(TURN_PAUSE * SAMPLE_RATE), dtype=numpy.int16)
    parts = [numpy.zeros(round(LEAD * SAMPLE_RATE), dtype=numpy.int16)]
    for turn in phrasing.turns:
        parts += [speak(turn, voice, rate), silence]
    return numpy.concatenate(parts)


def speech_power(samples: numpy.ndarray) -> float:
    """Mean power over the voiced 20 ms frames: those within 30 dB of the loudest."""
    frame = SAMPLE_RATE // 50
    signal = samples[: len(samples) // frame * frame].astype(numpy.float64).reshape(-1, frame)
    power = (signal ** 2).mean(axis=1)
    return float(power[power >= power.max() * 1e-3].mean())


def noise(kind: str, length: int, rng: numpy.random.Generator, others: Sequence[numpy.ndarray]) -> numpy.ndarray:
    """Noise of unit power: white, pink (1/f power) or babble (other recordings at random offsets)."""
    if kind == "white":
        made = rng.standard_normal(length)
    elif kind == "pink":
        spectrum = numpy.fft.rfft(rng.standard_normal(length))
        spectrum /= numpy.sqrt(numpy.maximum(numpy.arange(len(spectrum)), 1))
        made = numpy.fft.irfft(spectrum, n=length)
    else:
        made = numpy.zeros(length)
        for index in rng.choice(len(others), size=min(BABBLE_VOICES, len(others)), replace=False):
            voice = numpy.tile(others[index].astype(numpy.float64), length // len(others[index]) + 2)
            offset = int(rng.integers(len(others[index])))
            made += voice[offset:offset + length]
    return made / numpy.sqrt((made ** 2).mean())


def with_noise(samples: numpy.ndarray, kind: str, seed: int, others: Sequence[numpy.ndarray]) -> numpy.ndarray:
    scale = numpy.sqrt(speech_power(samples) / 10 ** (SNR_DB / 10))
    mixed = samples + scale * noise(kind, len(samples), numpy.random.default_rng(seed), others)
    return numpy.clip(numpy.rint(mixed), -32768, 32767).astype(numpy.int16)


def test_set(listeners: Sequence[Listener], per_grammar: int, quick: bool) -> list[Case]:
    """Every chosen phrasing in every voice, the rates taking turns (so each voice is heard at each rate),
    or with ``quick`` in one voice and rate, in turn; clean, then noisy."""
    conditions = [(voice, rate) for voice in VOICES for rate in RATES]
    clean = []
    for listener in listeners:
        for index, phrasing in enumerate(chosen_phrasings(listener, per_grammar)):
            if quick:
                chosen = [conditions[index % len(conditions)]]
            else:
                chosen = [(voice, RATES[(index + number) % len(RATES)]) for number, voice in enumerate(VOICES)]
            clean += [Case(listener, phrasing, voice, rate, None, recording(phrasing, voice, rate))
                      for voice, rate in chosen]
    noisy = []
    for index, case in enumerate(clean):
        others = [other.samples for other in clean if other.phrasing is not case.phrasing]
        kind = NOISES[index % len(NOISES)]
        noisy.append(Case(case.listener, case.phrasing, case.voice, case.rate, kind,
                          with_noise(case.samples, kind, index, others)))
    return clean + noisy


def hear(case: Case) -> Decoding:
    recogniser = case.listener.recognisers[case.phrasing.cell]
    session = case.listener.session(case.phrasing)
    audio = Audio(case.samples, f"{case.voice} {case.rate}", ())
    words, latencies, updates = [], [], []
    started = time.perf_counter()
    for heard in listen(session, recogniser, audio_chunks(audio)):
        updates.append(heard.update)
        if heard.event is not None:
            words += heard.event.text.split()
            latencies.append(recogniser.clock - heard.event.finish)
    seconds = time.perf_counter() - started
    result = judge(case.phrasing, session, updates, audio.duration + 1.0)
    return Decoding(case, tuple(words), result.verdict, result.got, seconds, tuple(latencies))


def word_edits(reference: Sequence[str], heard: Sequence[str]) -> int:
    """The Levenshtein distance between two word sequences."""
    row = list(range(len(heard) + 1))
    for position, said in enumerate(reference, start=1):
        previous, row[0] = row[0], position
        for column, word in enumerate(heard, start=1):
            previous, row[column] = row[column], min(row[column] + 1, row[column - 1] + 1, previous + (said != word))
    return row[-1]


def row(label: str, results: Sequence[Decoding]) -> str:
    if not results:
        return ""
    said = sum(len(r.reference) for r in results)
    edits = sum(word_edits(r.reference, r.words) for r in results)
    right = sum(r.verdict is Verdict.UNDERSTOOD for r in results)
    wrong = sum(r.verdict is Verdict.CONFIRMED_WRONG for r in results)
    audio = sum(len(r.case.samples) for r in results) / SAMPLE_RATE
    latencies = [latency for r in results for latency in r.latencies]
    p95 = numpy.percentile(latencies, 95) if latencies else float("nan")
    return (f"| {label} | {len(results)} | {audio:.0f} | {100 * edits / max(said, 1):.1f}% | "
            f"{100 * right / max(len(results), 1):.0f}% | {wrong} | "
            f"{sum(r.decode_seconds for r in results) / audio:.3f} | {1000 * p95:.0f} ms |\n")


def table(results: Sequence[Decoding]) -> str:
    text = ("| grammar, audio | recordings | audio s | WER | task right | confirmed wrong | RTF | latency p95 |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|\n")
    grammars = list(dict.fromkeys(r.case.listener.corpus.grammar.stem for r in results))
    for grammar in grammars:
        mine = [r for r in results if r.case.listener.corpus.grammar.stem == grammar]
        text += row(f"{grammar}, clean", [r for r in mine if r.case.noise is None])
        text += row(f"{grammar}, noisy", [r for r in mine if r.case.noise is not None])
    for kind in NOISES:
        text += row(f"all, {kind} noise", [r for r in results if r.case.noise == kind])
    text += row("**all, clean**", [r for r in results if r.case.noise is None])
    return text + row("**all, noisy**", [r for r in results if r.case.noise is not None])


def main() -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--quick", action="store_true", help="10 phrasings a grammar, one voice and rate each")
    options.add_argument("--per-grammar", type=int, help="phrasings taken from each corpus (default 24, quick 10)")
    options.add_argument("--failures", action="store_true", help="list every recording whose task was not right")
    arguments = options.parse_args()
    per_grammar = arguments.per_grammar or (10 if arguments.quick else 24)
    with tempfile.TemporaryDirectory() as scratch:
        listeners = [open_listener(path, scratch) for path in CORPORA]
    cases = test_set(listeners, per_grammar, arguments.quick)
    phrasings = len({id(case.phrasing) for case in cases})
    print(f"{phrasings} phrasings, {len(cases)} recordings ({', '.join(VOICES)} at {', '.join(map(str, RATES))} "
          f"words a minute; noise at {SNR_DB:g} dB SNR)\n")
    results = [hear(case) for case in cases]
    print(table(results))
    print(f"targets: {TARGETS}")
    if arguments.failures:
        for result in results:
            if result.verdict is not Verdict.UNDERSTOOD:
                case = result.case
                print(f"- {case.phrasing.where} {case.voice} {case.rate} {case.noise or 'clean'}: "
                      f"{result.verdict.value}; said {case.phrasing.text!r}, heard {' '.join(result.words)!r}, "
                      f"got {result.got}")
    return 1 if any(r.verdict is Verdict.CONFIRMED_WRONG for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
