"""`coldc demo --speech`: the bundled recordings of the demo instruction and its "yes" heard through the
speech recogniser into the same chain, to the same task as the typed and pointed demo, planned and verified."""

from click.testing import CliRunner
from support.paths import ROOT
from support.recognition import MISHEARD

from coldc.commands.cli import main
from coldc.commands.demo import bundled_inputs, run_demo
from coldrt.cell.task import PartType, Stage, Task


@MISHEARD
def test_the_spoken_demo_gives_the_pointed_demo_s_task_and_a_verified_program(tmp_path):
    printed: list[str] = []
    result = run_demo(tmp_path / "out", printed.append, bundled_inputs(speech=True))
    assert result.task == Task("instruction", (PartType("A", (Stage(("lathe",)), Stage(("mill1", "mill2"))), 4),))
    assert result.ok
    heard = [exchange.step.text.split()[2] for exchange in result.exchanges if exchange.step.event is not None]
    assert heard[:5] == ["take", "a", "part", "from", "the"] and heard[-1] == "yes"
    transcript = (result.out_dir / "session.txt").read_text(encoding="utf-8")
    assert transcript == (ROOT / "examples" / "sessions" / "machine_tending_audio.expected").read_text(encoding="utf-8")


def test_speech_and_a_session_of_one_s_own_exclude_each_other(tmp_path):
    session = ROOT / "examples" / "sessions" / "machine_tending_demo.session"
    result = CliRunner().invoke(main, ["demo", "--speech", "--session", str(session), "-o", str(tmp_path)])
    assert result.exit_code == 2
    assert "TIME say FILE.wav" in result.output
