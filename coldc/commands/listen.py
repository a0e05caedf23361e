"""`coldc listen`: recordings (or the microphone) through the speech recogniser into a dialog session.

The grammar is built as ``coldc repl`` builds it; each recording becomes a ``say`` step of a session
(:mod:`coldrt.dialog.session_file`), so what is printed for every word heard is what the repl prints for
a step, and a recording's transcript reads as the session file that would replay it. The last line
says what was accepted: the task or the command.
"""

from __future__ import annotations

import json
import queue
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import click

from coldc.commands.dialog_commands import open_session
from coldrt.cell.cell import Cell
from coldrt.dialog.dialog import DialogSession, DialogUpdate
from coldrt.dialog.session_file import SessionStep, SpokenFile, exchange_text, exchanges
from coldrt.speech.audio import SAMPLE_RATE, AudioError, read_wav

if TYPE_CHECKING:
    from coldrt.speech.recogniser import SpeechRecogniser

GAP = 1.0
"""Seconds of the session's clock between one recording's end and the next one's start."""

MIC_CHUNK = 1600
"""Samples the microphone gives at a time (0.1 s)."""


@click.command("listen")
@click.argument("grammar_file", metavar="GRAMMAR", type=click.Path(exists=True, dir_okay=False))
@click.argument("recordings", metavar="FILE.wav...", nargs=-1, type=click.Path(dir_okay=False))
@click.option("--cell", "cell_file", type=click.Path(exists=True, dir_okay=False),
              help="A cell file (.toml): its machine and location names are spoken; an instruction becomes its task.")
@click.option("--scene", "scene_file", type=click.Path(exists=True, dir_okay=False),
              help="A scene file (.toml): its objects are what is spoken about.")
@click.option("--mic", is_flag=True, help="Listen to the default sound input instead of files, until Ctrl-C.")
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object a line per word heard and per end of utterance, as `coldc repl --json`.")
@click.option("--cache", "cache_dir", type=click.Path(file_okay=False),
              help="Keep the built grammar module here (rebuilt only when the grammar changed).")
def listen_command(grammar_file: str, recordings: tuple[str, ...], cell_file: str | None, scene_file: str | None,
                   mic: bool, as_json: bool, cache_dir: str | None) -> None:
    """Hear WAV recordings (16 kHz mono is best; others are converted) word by word: each word with the
    dialog's update, then the accepted task or command (docs/speech.md)."""
    if (cell_file is None) == (scene_file is None):
        raise click.UsageError("give the cell (--cell CELL) or the scene (--scene SCENE) that is spoken about")
    if mic == bool(recordings):
        raise click.UsageError("give WAV files to hear, or --mic to listen to the sound input")
    steps = say_steps(recordings)
    session = open_session(grammar_file, scene_file, cell_file, cache_dir)
    from coldrt.dialog.session_file import HEARING_ERRORS, speech_recogniser

    try:
        recogniser = speech_recogniser(session)
    except HEARING_ERRORS as problem:
        click.echo(f"error: {grammar_file}: {problem}", err=True)
        sys.exit(1)
    for name in recogniser.unpronounceable:
        click.echo(f"note: {name!r} has no pronunciation, so it cannot be said (point at it instead)", err=True)
    show = _shower(session.cell, as_json)
    last = session.current()
    if mic:
        last = _listen_to_microphone(session, recogniser, show)
    else:
        try:
            for step, update in exchanges(session, steps):
                show(step, update)
                last = update
        except HEARING_ERRORS as problem:
            click.echo(f"error: {problem}", err=True)
            sys.exit(1)
    if not as_json:
        click.echo(_conclusion(last))


def say_steps(paths: tuple[str, ...], start: float = 0.0) -> list[SessionStep]:
    """A ``say`` step for each recording, one after the other from ``start`` with :data:`GAP` between
    them. Each is read now, so a file that is not speech is a usage error before anything is built;
    what was done to one to make it 16 kHz mono is said on stderr."""
    steps = []
    for path in paths:
        try:
            audio = read_wav(path)
        except AudioError as problem:
            raise click.UsageError(str(problem)) from None
        for note in audio.notes:
            click.echo(f"note: {path}: {note}", err=True)
        steps.append(SessionStep(f"{start:g} say {path}", spoken=SpokenFile(Path(path), start, audio.duration)))
        start += audio.duration + GAP
    return steps


def _shower(cell: Cell | None, as_json: bool) -> Callable[[SessionStep, DialogUpdate], None]:
    """How each word heard is printed: as the repl prints a step, or as one line of JSON."""
    from coldrt.dialog.outcome import json_line

    def show(step: SessionStep, update: DialogUpdate) -> None:
        if as_json:
            click.echo(json_line(step, update, cell))
        else:
            click.echo(exchange_text(step, update).rstrip("\n"))

    return show


def _conclusion(update: DialogUpdate) -> str:
    """The last lines: what the dialog accepted, or what it still waits for."""
    from coldc.commands.demo import describe_task
    from coldrt.dialog.outcome import command_json

    if update.accepted and update.task is not None:
        return "accepted " + "\n".join(describe_task(update.task))
    if update.accepted:
        return f"accepted command: {json.dumps(command_json(update), ensure_ascii=False)}"
    if update.question is not None:
        return f"nothing accepted yet; the dialog asks: {update.question.text}"
    return f"nothing accepted ({update.status.value})"


def _listen_to_microphone(session: DialogSession, recogniser: SpeechRecogniser,
                          show: Callable[[SessionStep, DialogUpdate], None]) -> DialogUpdate:
    """The default sound input through the recogniser until Ctrl-C; the last update."""
    from coldrt.dialog.session_file import heard_text
    from coldrt.speech.listening import listen

    chunks = _microphone()
    last = session.current()
    click.echo("listening to the sound input (Ctrl-C stops)", err=True)
    try:
        for heard in listen(session, recogniser, chunks):
            text = heard_text(heard.event) if heard.event else f"{recogniser.clock:g} end"
            show(SessionStep(text, event=heard.event), heard.update)
            last = heard.update
    except KeyboardInterrupt:
        pass
    return last


def _microphone() -> Iterator[bytes]:
    """16-bit PCM from the default input device, 0.1 s at a time; without one, a clear message and exit 1."""
    try:
        import sounddevice
    except (ImportError, OSError) as problem:  # OSError: the package is there, the PortAudio library is not
        click.echo(f"error: no sound input: the sounddevice package cannot be used here ({problem}); install "
                   "PortAudio (Debian: apt-get install libportaudio2) or give WAV files instead of --mic", err=True)
        sys.exit(1)
    blocks: queue.Queue[bytes] = queue.Queue()
    try:
        stream = sounddevice.RawInputStream(samplerate=SAMPLE_RATE, channels=1, dtype="int16", blocksize=MIC_CHUNK,
                                            callback=lambda data, frames, time, status: blocks.put(bytes(data)))
    except sounddevice.PortAudioError as problem:  # no input device, or not allowed to open it
        click.echo(f"error: cannot open the sound input: {problem}", err=True)
        sys.exit(1)

    def chunks() -> Iterator[bytes]:
        with stream:
            while True:
                yield blocks.get()

    return chunks()
