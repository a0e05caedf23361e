"""The ``coldc`` command: a thin layer over the compiler and runtime stages.

Each command reads files, calls one stage, and turns its diagnostics into ``path:line:col`` messages
and an exit status (:mod:`coldc.commands.reporting`); no stage logic lives here. The grammar commands
(check, build, fmt) are here; the cell commands, the dialog commands and `coldc listen` have modules of
their own.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import click

from coldc import __version__
from coldc.commands.cell_commands import export, plan_command, rapid_command, travel_command, verify_command
from coldc.commands.dialog_commands import demo_command, repl_command, serve_command
from coldc.commands.listen import listen_command
from coldc.commands.reporting import fail, report
from coldc.corpus import corpus_command
from coldrt.diagnostics import Diagnostic, DiagnosticError


def _checker_for(path: str) -> Callable[[str], Sequence[Diagnostic]]:
    """The checker for a file, chosen by its suffix: ``.cold`` grammars, ``.toml`` cell and task files."""
    suffix = Path(path).suffix.lower()
    if suffix == ".cold":
        from coldc.cold.checker import check_file

        return check_file
    if suffix == ".toml":
        from coldc.cellfiles.cellfile import check_file

        return check_file
    raise click.UsageError(f"{path}: coldc reads COLD grammars (.cold) and cell files (.toml)")


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="coldc")
def main() -> None:
    """coldc: compile COLD multimodal grammars and robot-cell descriptions, plan, and emit RAPID."""


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--format", "output_format", type=click.Choice(["text", "json"]), default="text", show_default=True,
    help="text: path:line:col messages with the source line; json: a list of objects for editors.",
)
def check(files: tuple[str, ...], output_format: str) -> None:
    """Check COLD grammars (.cold) and cell or task files (.toml) and report every problem found."""
    diagnostics: list[Diagnostic] = []
    for path in files:
        diagnostics.extend(_checker_for(path)(path))
    if report(diagnostics, output_format):
        sys.exit(1)


@main.command()
@click.argument("source", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Directory the generated module is written to (created if missing).")
@click.option("--force", is_flag=True,
              help="Replace the target even if coldc did not write it or wrote it for another source.")
def build(source: str, out_dir: str, force: bool) -> None:
    """Generate a Python module from a COLD grammar (.cold) or a cell file (.toml); skipped when
    nothing changed."""
    suffix = Path(source).suffix.lower()
    if suffix == ".cold":
        from coldc.codegen.grammar_module import build_grammar as build_module
    elif suffix == ".toml":
        from coldc.codegen.cell_module import build_cell as build_module
    else:
        raise click.UsageError(f"{source}: coldc build reads COLD grammars (.cold) and cell files (.toml)")

    try:
        result = build_module(source, out_dir, force=force)
    except DiagnosticError as problem:
        fail(problem)
    report(result.warnings)
    click.echo(f"wrote {result.module}" if result.written else f"up to date: {result.module}")


@main.command("fmt")
@click.argument("files", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--check", "check_only", is_flag=True, help="Print nothing; exit 1 if a file is not in canonical layout.")
@click.option("--write", is_flag=True, help="Rewrite each file in canonical layout.")
def fmt(files: tuple[str, ...], check_only: bool, write: bool) -> None:
    """Print COLD grammars (.cold) in canonical layout; comments are kept."""
    if check_only and write:
        raise click.UsageError("--check and --write exclude each other")
    from coldc.cold.formatter import format_file

    results = []
    for path in files:
        if Path(path).suffix.lower() != ".cold":
            raise click.UsageError(f"{path}: coldc fmt formats COLD grammars (.cold)")
        results.append(format_file(path))
    if report([d for result in results for d in result.diagnostics]):
        sys.exit(1)
    for result in results:
        if result.text is None:
            continue  # it does not parse: reported above
        if check_only and result.changed:
            click.echo(f"{result.path}: not in canonical layout (coldc fmt --write {result.path})", err=True)
        elif write and result.changed:
            Path(result.path).write_text(result.text, encoding="utf-8")
            click.echo(f"formatted {result.path}", err=True)
        elif not check_only and not write:
            click.echo(result.text, nl=False)
    if check_only and any(result.changed for result in results):
        sys.exit(1)


for command in (export, plan_command, rapid_command, verify_command, travel_command,
                repl_command, listen_command, serve_command, demo_command, corpus_command):
    main.add_command(command)


if __name__ == "__main__":  # pragma: no cover
    main()
