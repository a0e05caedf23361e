"""The coldc commands that hold a dialog: the repl, the browser server and the demo of the whole chain.

Each builds a COLD grammar into a module, opens a dialog session over it and reports the build's
diagnostics like every other command.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import click

from coldc.commands.reporting import fail, report
from coldrt.diagnostics import DiagnosticError
from coldrt.dialog.dialog import DialogSession
from coldrt.dialog.session_file import SessionStep


def open_session(grammar_file: str, scene_file: str | None, cell_file: str | None,
                 cache_dir: str | None) -> DialogSession:
    """A dialog session over the built grammar (kept in ``cache_dir``, else built in a temporary folder)
    with its scene and cell; a mistake in a file is reported and exits 1, the build's warnings are shown."""
    import tempfile

    from coldc.codegen.grammar_module import build_grammar
    from coldrt.dialog.session_file import import_grammar
    from coldrt.spatial.scene_file import load_scene

    with tempfile.TemporaryDirectory() as temporary:
        try:
            built = build_grammar(grammar_file, cache_dir or temporary)
            scene = load_scene(scene_file) if scene_file else None
            if cell_file:
                from coldc.cellfiles.cellfile import load_cell

                cell = load_cell(cell_file)
            else:
                cell = None
            grammar = import_grammar(built.module)
        except DiagnosticError as problem:
            fail(problem)
    report(built.warnings)
    return DialogSession(grammar, scene=scene, cell=cell)


@click.command("repl")
@click.argument("grammar_file", metavar="GRAMMAR", type=click.Path(exists=True, dir_okay=False))
@click.option("--scene", "scene_file", type=click.Path(exists=True, dir_okay=False),
              help="A scene file (.toml) that references are resolved against.")
@click.option("--cell", "cell_file", type=click.Path(exists=True, dir_okay=False),
              help="A cell file (.toml): a complete instruction becomes the planner's task.")
@click.option("--script", "script_file", type=click.Path(exists=True, dir_okay=False),
              help="Replay a session file (one event a line, with times) and print every update.")
@click.option("--audio", "audio_files", metavar="FILE.wav", multiple=True, type=click.Path(dir_okay=False),
              help="Hear this recording first, word by word (repeatable); then type as usual.")
@click.option("--cache", "cache_dir", type=click.Path(file_okay=False),
              help="Keep the built grammar module here (rebuilt only when the grammar changed).")
@click.option("--word-by-word", is_flag=True,
              help="Interactive: a line does not end the utterance; an empty line does.")
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object a line per step (the update; an accepted instruction's task or command).")
def repl_command(grammar_file: str, scene_file: str | None, cell_file: str | None, script_file: str | None,
                 audio_files: tuple[str, ...], cache_dir: str | None, word_by_word: bool, as_json: bool) -> None:
    """Talk to a COLD grammar: type words and gestures like @point(box3) or `say FILE.wav`, replay a
    session file, or hear recordings."""
    from coldc.commands.listen import GAP, say_steps
    from coldrt.dialog.outcome import json_lines
    from coldrt.dialog.session_file import HEARING_ERRORS, interact, load_session, transcript

    if script_file and audio_files:
        raise click.UsageError("--audio and --script exclude each other: put `TIME say FILE.wav` steps in the "
                               "session file instead")
    spoken = say_steps(audio_files)
    session = open_session(grammar_file, scene_file, cell_file, cache_dir)
    cell = session.cell

    def shown(steps: Sequence[SessionStep]) -> str:
        return json_lines(session, steps, cell) if as_json else transcript(session, tuple(steps))

    if script_file:
        try:
            spoken = list(load_session(script_file, session.description, session.scene, cell))
        except DiagnosticError as problem:
            fail(problem)
    try:
        click.echo(shown(spoken), nl=False)
    except HEARING_ERRORS as problem:
        click.echo(f"error: {problem}", err=True)
        sys.exit(1)
    if script_file:
        return
    click.echo(f"{session.description.name}: type words and gestures (@point(box3)) or say FILE.wav; end, undo, "
               "reset; Ctrl-D quits.", err=True)
    start = sum(step.spoken.seconds + GAP for step in spoken if step.spoken)  # typing goes on after them
    interact(session, sys.stdin, click.echo, session.scene, word_by_word, shown if as_json else None, start)


@click.command("serve")
@click.argument("grammar_file", metavar="GRAMMAR", type=click.Path(exists=True, dir_okay=False))
@click.option("--cell", "cell_file", required=True, type=click.Path(exists=True, dir_okay=False),
              help="The cell file (.toml) shown by the cameras and planned for.")
@click.option("--scene", "scene_file", type=click.Path(exists=True, dir_okay=False),
              help="A scene file (.toml) that references are resolved against.")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to bind; anything but loopback lets other machines in.")
@click.option("--port", default=8765, show_default=True, type=click.IntRange(min=0, max=65535),
              help="Port to listen on (0: a free one).")
@click.option("--cache", "cache_dir", type=click.Path(file_okay=False),
              help="Keep the built grammar module here (rebuilt only when the grammar changed).")
def serve_command(grammar_file: str, cell_file: str, scene_file: str | None, host: str, port: int,
                  cache_dir: str | None) -> None:
    """A local web page: the cell through its cameras; click to point, hold to talk or type (docs/serve.md)."""
    import tempfile

    from coldc.cellfiles.cellfile import load_cell
    from coldc.codegen.grammar_module import build_grammar
    from coldc.commands.serve import serve_forever
    from coldrt.dialog.session_file import import_grammar
    from coldrt.spatial.scene_file import load_scene

    with tempfile.TemporaryDirectory() as temporary:
        try:
            built = build_grammar(grammar_file, cache_dir or temporary)
            cell = load_cell(cell_file)
            scene = load_scene(scene_file) if scene_file else None
            grammar = import_grammar(built.module)
        except DiagnosticError as problem:
            fail(problem)
        report(built.warnings)
        try:
            def ready(bound: int) -> None:
                click.echo(f"serving {cell.name} on http://{host}:{bound}/ (Ctrl-C stops)", err=True)

            serve_forever(grammar, cell, scene, host=host, port=port, ready=ready)
        except OSError as problem:
            click.echo(f"error: cannot listen on {host}:{port}: {problem.strerror or problem}", err=True)
            sys.exit(1)


@click.command("demo")
@click.option("-o", "--output", "out_dir", default="coldc-demo", show_default=True, type=click.Path(file_okay=False),
              help="Directory every file of the demo is written to (created if missing).")
@click.option("--session", "session_file", type=click.Path(exists=True, dir_okay=False),
              help="Your own session file for examples/machine_tending.cold instead of the bundled one.")
@click.option("--cell", "cell_file", type=click.Path(exists=True, dir_okay=False),
              help="Your own cell file instead of the bundled parallel cell.")
@click.option("--speech", is_flag=True,
              help="Speak the instruction: the bundled recording of it goes through the speech recogniser.")
def demo_command(out_dir: str, session_file: str | None, cell_file: str | None, speech: bool) -> None:
    """The whole chain on a bundled example: a spoken and pointed instruction, its task, POPStar's
    schedule, the RAPID module and its verification in PyBullet (docs/api.md)."""
    from dataclasses import replace

    from coldc.commands.demo import DemoFailed, bundled_inputs, run_demo
    from coldrt.dialog.session_file import HEARING_ERRORS
    from coldrt.planning.planner import Infeasible

    if speech and session_file:
        raise click.UsageError("--speech plays the bundled recording; to hear your own, put `TIME say FILE.wav` "
                               "in your session file")
    inputs = bundled_inputs(speech=speech)
    if session_file:
        inputs = replace(inputs, session=Path(session_file))
    if cell_file:
        inputs = replace(inputs, cell=Path(cell_file))
    try:
        result = run_demo(out_dir, click.echo, inputs)
    except DiagnosticError as problem:
        fail(problem)
    except (DemoFailed, Infeasible, *HEARING_ERRORS) as problem:
        click.echo(f"error: {problem}", err=True)
        sys.exit(1)
    except OSError as problem:
        click.echo(f"error: cannot write into {out_dir}: {problem.strerror}", err=True)
        sys.exit(1)
    if not result.ok:
        sys.exit(1)
