"""Generated grammar modules: both examples build, parse commands into the expected frames (speech,
gesture, mixed), parse incrementally, build deterministically, skip unchanged builds and run with
only coldrt (never coldc) importable."""

import hashlib
import json
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import lark
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from support.modules import import_module_file
from support.paths import EXAMPLES, ROOT

from coldc.codegen.grammar_module import build_grammar, module_name
from coldc.commands.cli import main
from coldrt.cold import library
from coldrt.cold.events import Gesture, Press, Word
from coldrt.cold.library import FUNCTIONS
from coldrt.cold.meaning import (
    Record,
    Relation,
    RelationKind,
    RouteStage,
    Selection,
    Symbol,
    Target,
)
from coldrt.cold.session import Expected, ParseStatus
from coldrt.diagnostics import DiagnosticError


def said(text: str, start: float = 0.0) -> list[Word]:
    """One word a second from `start`, each lasting 0.4 s."""
    return [Word(word, start + i, start + i + 0.4) for i, word in enumerate(text.split())]


def point(kind: str, name: str, time: float) -> Gesture:
    return Gesture("point", Target(kind, name), time)


def pick(what, where=None):
    act = "pick" if where is None else "place"
    return Record.of(act=Symbol(act), what=what, where=where)


RED = Symbol("red")

PICK_AND_PLACE = [
    # speech only
    ("pick up the round object to the left of the red one",
     pick(Selection(shape=Symbol("round"),
                    where=Relation(RelationKind.LEFT_OF, Selection(color=RED)))), []),
    ("put the small red cube next to the blue ball onto the table",
     pick(Selection(kind=Symbol("box"), size=Symbol("small"), color=RED,
                    where=Relation(RelationKind.NEAR, Selection(kind=Symbol("ball"), color=Symbol("blue")))),
          Record.of(relation=Symbol("on"), ref=Selection(kind=Symbol("table")))), []),
    ("give me it", Record.of(act=Symbol("hand_over"), what=Record.of(refers_to=Symbol("last")), where=None), []),
    # gesture only
    ("", pick(Target("object", "box3"), Target("location", "shelf")),
     [point("object", "box3", 0.0), point("location", "shelf", 1.0)]),
    # mixed: "this" fused with a gesture during it, "there" with one just after it
    ("put this there", pick(Target("object", "box3"), Record.of(relation=Symbol("at"), ref=Target("location", "tray"))),
     [point("object", "box3", 1.2), point("location", "tray", 2.9)]),
    # mixed: the gesture comes before its anchor word, inside the window
    ("give me that", Record.of(act=Symbol("hand_over"), what=Target("object", "cup1"), where=None),
     [point("object", "cup1", 1.0)]),
]


@pytest.mark.parametrize("words, frame, gestures", PICK_AND_PLACE)
def test_pick_and_place_frames(frozen_grammars, words, frame, gestures):
    result = frozen_grammars["pick_and_place"].parse(said(words) + gestures)
    assert result.rejected == () and result.complete
    assert result.frame == frame and result.unbound == ()


def job(count, route, type_=None):
    return Record.of(type=type_, count=count, route=route)


MACHINE_TENDING = [
    ("take a part from the feeder put it in the lathe then in one of the mills then on the out belt make ten",
     Record.of(jobs=(job(10, (RouteStage(("lathe",)), RouteStage(("mill",)))),), order=Symbol("free")), []),
    ("first make five of type a then 3 of type b",
     Record.of(jobs=(job(5, None, "A"), job(3, None, "B")), order=Symbol("finished")), []),
    ("take one from the input put it in the lathe or the mill then to the output make 2 parts of type c",
     Record.of(jobs=(job(2, (RouteStage(("lathe", "mill")),), "C"),), order=Symbol("free")), []),
    # pointing at a machine: a gesture standing for words ("in @mill2"), and a gesture just before
    # "this machine" that is fused with it
    ("get a blank from the feeder put it in",
     Record.of(jobs=(job(None, (RouteStage(("mill2",)), RouteStage(("lathe1",)))),), order=Symbol("free")),
     [point("machine", "mill2", 8.0), *said("then in", 9.0), point("machine", "lathe1", 10.8),
      *said("this machine then on the out belt", 11.0)]),
]


@pytest.mark.parametrize("words, frame, more", MACHINE_TENDING)
def test_machine_tending_frames(frozen_grammars, words, frame, more):
    result = frozen_grammars["machine_tending"].parse(said(words) + more)
    assert result.rejected == () and result.complete
    assert result.frame == frame


def test_a_gesture_outside_its_window_is_not_bound(frozen_grammars):
    late = frozen_grammars["pick_and_place"].parse(said("give me that") + [point("object", "cup1", 9.0)])
    assert late.complete and late.frame["what"] is None
    assert late.unbound == (point("object", "cup1", 9.0),)


def test_after_timing_takes_only_later_gestures(tmp_path):
    grammar = tmp_path / "after.cold"
    grammar.write_text('modality speech : words;\nmodality point : gesture(object);\n'
                       'rule a = "there" & @point<object>:g within 1s after => g;\n')
    module = import_module_file(build_grammar(str(grammar), str(tmp_path)).module)
    before = module.parse([point("object", "early", 0.0), Word("there", 0.5, 0.7)])
    after = module.parse([Word("there", 0.5, 0.7), point("object", "late", 1.5)])
    assert before.complete and before.frame is None and after.frame == Target("object", "late")
    assert module.GRAMMAR.fusions[0].timing == "after" and module.GRAMMAR.fusions[0].window == 1.0


def test_the_session_says_what_may_come_next_and_undoes(frozen_grammars):
    session = frozen_grammars["pick_and_place"].Session()
    first = session.current()
    assert first.status is ParseStatus.INCOMPLETE
    assert {"pick", "put", "give"} <= set(first.expected.words)
    assert ("point", "object") in first.expected.gestures and not first.expected.end
    update = session.feed(Word("pick", 0.0))
    assert update.status is ParseStatus.INCOMPLETE and "up" in update.expected.words
    assert "pick" not in update.expected.words
    for word in "up the red ball".split():
        update = session.feed(Word(word, 1.0))
    assert update.status is ParseStatus.COMPLETE and update.expected.end
    assert update.frame == pick(Selection(kind=Symbol("ball"), color=RED))
    assert "to" in update.expected.words  # the command could still go on: "... to the left of ..."
    undone = session.undo()
    assert undone.status is ParseStatus.INCOMPLETE and "ball" in undone.expected.words
    again = session.feed(Word("cube", 2.0))
    assert again.frame == pick(Selection(kind=Symbol("box"), color=RED))
    session.reset()
    assert session.events == () and session.current().expected == first.expected


def test_partial_values_of_completed_parts(frozen_grammars):
    session = frozen_grammars["pick_and_place"].Session()
    for word in "put the red cube on".split():
        update = session.feed(Word(word, 0.0))
    assert ("object", Selection(kind=Symbol("box"), color=RED)) in update.partial


def test_what_does_not_fit_is_rejected_and_the_session_goes_on(frozen_grammars):
    session = frozen_grammars["pick_and_place"].Session()
    session.feed(Word("pick", 0.0))
    cases = [
        (Word("banana", 1.0), "unknown word 'banana'"),
        (Word("give", 1.0), "the word 'give' cannot come here"),
        (Gesture("laser", Target("object", "x"), 1.0), "the grammar has no modality 'laser'"),
        (Gesture("point", Target("machine", "x"), 1.0), "modality 'point' carries no 'machine' gestures"),
        (Press("point", "stop", 1.0), "modality 'point' has no symbol 'stop'"),
        (Word("up", 1.0, modality="keyboard"), "the grammar has no words modality 'keyboard'"),
    ]
    for event, message in cases:
        update = session.feed(event)
        assert update.status is ParseStatus.REJECTED and update.message == message
    assert session.feed(Word("up", 1.0)).status is ParseStatus.INCOMPLETE


def test_answers_parse_from_their_entry_rule(frozen_grammars):
    module = frozen_grammars["pick_and_place"]
    assert module.GRAMMAR.entry_rules == ("command", "object", "place", "answer", "correction", "place_correction")
    assert module.parse(said("no the blue one"), start="correction").frame == Selection(color=Symbol("blue"))
    assert module.parse(said("yes"), start="answer").frame is True
    with pytest.raises(ValueError, match="not an entry rule"):
        module.Session("relation")


def test_numbers_from_digits_and_words(frozen_grammars):
    module = frozen_grammars["machine_tending"]
    assert module.parse(said("make 12")).frame["jobs"][0]["count"] == 12
    assert module.parse(said("make 2.5")).frame["jobs"][0]["count"] == 2.5
    assert module.parse(said("make twelve")).frame["jobs"][0]["count"] == 12


def test_the_description_lists_modalities_rules_slots_fusions_and_dialog(frozen_grammars):
    description = frozen_grammars["pick_and_place"].GRAMMAR
    assert description.name == "pick_and_place" and description.start == "command"
    assert [(m.name, m.kind, m.values) for m in description.modalities] == [
        ("speech", "words", ()), ("point", "gesture", ("object", "location"))]
    assert ("pick", "W_PICK") in description.modality("speech").terminals
    assert description.modality("point").terminals == (("location", "G_POINT_LOCATION"),
                                                       ("object", "G_POINT_OBJECT"))
    assert description.rule("command").slots == ("act", "what", "where")
    assert description.rule("command").variables[3] == ("o", "p")
    [deictic] = [f for f in description.fusions if f.rule == "object"]
    assert (deictic.modality, deictic.kinds, deictic.timing, deictic.window, deictic.variable) == (
        "point", ("object",), "either", 1.5, "g")
    missing = next(turn for turn in description.dialog if turn.turn == "missing")
    assert (missing.rule, missing.slot, missing.expect) == ("command", "where", "place")
    assert missing.utterance == ("Where should I put ", ("what",), "?")


def test_every_function_of_the_table_is_the_library_attribute_generated_modules_call():
    for name, entry in FUNCTIONS.items():
        assert entry.name == name and getattr(library, name) is entry.function, name
    assert library.concat((1,), None, (2, 3)) == (1, 2, 3) and library.concat((1,), 5) is None
    assert library.number("12") == 12 and library.number("x") is None and library.count(None) == 0
    assert library.add(1, "a") is None and library.divide(1, 0) is None and library.coalesce(None, 2) == 2
    assert library.first(()) is None and library.last((1, 2)) == 2 and library.append(None, 1) == (1,)


def test_builds_are_deterministic_and_name_sources_relative(tmp_path):
    copy = tmp_path / "src"
    shutil.copytree(EXAMPLES, copy, ignore=shutil.ignore_patterns("rapid*", "tasks"))
    first = build_grammar(str(EXAMPLES / "pick_and_place.cold"), str(tmp_path / "a"))
    second = build_grammar(str(copy / "pick_and_place.cold"), str(tmp_path / "b"))
    text = first.module.read_bytes()
    assert text == second.module.read_bytes()
    assert str(ROOT).encode() not in text and str(tmp_path).encode() not in text
    head = text.decode("ascii").splitlines()[:3]
    assert head[0] == "# Generated by coldc 0.1.0 from the COLD grammar 'pick_and_place.cold' -- do not edit."
    assert head[2] == "# sources: ('pick_and_place.cold', 'common/answers.cold')"
    module = import_module_file(first.module)
    assert module.SOURCES == tuple((name, hashlib.sha256((EXAMPLES / name).read_bytes()).hexdigest())
                                   for name in ("pick_and_place.cold", "common/answers.cold"))


def test_builds_are_skipped_until_a_source_or_an_import_changes(tmp_path):
    shutil.copytree(EXAMPLES / "common", tmp_path / "common")
    source = tmp_path / "tending.cold"
    source.write_text((EXAMPLES / "machine_tending.cold").read_text(), encoding="utf-8")
    out = str(tmp_path / "out")
    assert build_grammar(str(source), out).written
    assert not build_grammar(str(source), out).written
    numbers = tmp_path / "common" / "numbers.cold"
    numbers.write_text(numbers.read_text().replace('"twenty" => 20;', '"twenty" => 20;\n  "dozen" => 12;'))
    rebuilt = build_grammar(str(source), out)
    assert rebuilt.written
    assert import_module_file(rebuilt.module).parse(said("make dozen")).frame["jobs"][0]["count"] == 12
    assert not build_grammar(str(source), out).written
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["tending.py", "tending.speech.jsgf"]  # no temporary
    # files left: the module, and its speech grammar beside it


def test_a_stale_module_is_replaced_and_a_foreign_file_only_with_force(tmp_path):
    target = tmp_path / "pick_and_place.py"
    header = "# fingerprint: " + "0" * 64 + "\n# sources: ('pick_and_place.cold',)\n"
    target.write_text("# Generated by coldc 0.0.1 from the COLD grammar 'pick_and_place.cold' -- do not edit.\n"
                      + header)
    assert build_grammar(str(EXAMPLES / "pick_and_place.cold"), str(tmp_path)).written
    assert "COMPILED = CompiledGrammar(" in target.read_text()
    target.write_text(header)
    with pytest.raises(DiagnosticError, match="was not written by coldc build"):
        build_grammar(str(EXAMPLES / "pick_and_place.cold"), str(tmp_path))
    assert build_grammar(str(EXAMPLES / "pick_and_place.cold"), str(tmp_path), force=True).written


def test_the_module_runs_with_only_coldrt_and_lark_on_the_path(tmp_path):
    build_grammar(str(EXAMPLES / "pick_and_place.cold"), str(tmp_path / "out"))
    shutil.copytree(ROOT / "runtime", tmp_path / "rt" / "coldrt", ignore=shutil.ignore_patterns("__pycache__"))
    # lark is copied on its own: its site-packages folder may also hold an installed coldc
    shutil.copytree(Path(lark.__file__).parent, tmp_path / "deps" / "lark",
                    ignore=shutil.ignore_patterns("__pycache__"))
    program = (
        "import json, sys\n"
        f"sys.path[:] = {[str(tmp_path / 'out'), str(tmp_path / 'rt'), str(tmp_path / 'deps')]!r}"
        " + [p for p in sys.path if 'site-packages' not in p]\n"
        "try:\n    import coldc\nexcept ImportError:\n    pass\nelse:\n    raise SystemExit('coldc is importable')\n"
        "import pick_and_place as g\n"
        "from coldrt.cold.events import Word, Gesture\n"
        "from coldrt.cold.meaning import Target\n"
        "r = g.parse([Word('give', 0.0), Word('me', 1.0), Word('this', 2.0),"
        " Gesture('point', Target('object', 'b7'), 2.2)])\n"
        "assert not [n for n in sys.modules if n.startswith('coldc')]\n"
        "assert g.__file__.startswith(sys.path[0]) and sys.modules['coldrt'].__file__.startswith(sys.path[1])\n"
        "print(json.dumps([r.complete, r.frame['act'].name, r.frame['what'].name]))\n"
    )
    done = subprocess.run([sys.executable, "-I", "-S", "-c", program], capture_output=True, text=True,
                          cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == [True, "hand_over", "b7"]


def test_build_command_for_grammars(tmp_path):
    runner = CliRunner()
    for name in ("pick_and_place", "machine_tending"):
        source = str(EXAMPLES / f"{name}.cold")
        first = runner.invoke(main, ["build", source, "-o", str(tmp_path)])
        assert first.exit_code == 0 and first.output == f"wrote {tmp_path / name}.py\n"
        second = runner.invoke(main, ["build", source, "-o", str(tmp_path)])
        assert second.exit_code == 0 and second.output == f"up to date: {tmp_path / name}.py\n"
    bad = tmp_path / "bad.cold"
    bad.write_text('modality speech : words;\nrule a = "go" nowhere;\n')
    failed = runner.invoke(main, ["build", str(bad), "-o", str(tmp_path)])
    assert failed.exit_code == 1 and f"{bad}:2:15: error: undefined rule or lexicon 'nowhere'" in failed.output
    assert not (tmp_path / "bad.py").exists()
    other = tmp_path / "notes.txt"
    other.write_text("not a grammar")
    refused = runner.invoke(main, ["build", str(other), "-o", str(tmp_path)])
    assert refused.exit_code == 2 and "reads COLD grammars (.cold) and cell files (.toml)" in refused.output


def test_module_names():
    assert module_name("examples/pick_and_place.cold") == "pick_and_place"
    assert module_name("my grammar-2.cold") == "my_grammar_2"
    assert module_name("2d.cold") == "grammar_2d" and module_name("import.cold") == "import_"


CONSTRUCTS = '''grammar constructs;
modality speech : words;
modality point : gesture(object, location);
modality panel : symbols(go, stop);

rule command
  = "move" @point:t ("by" digits:n ("cm" | "mm":mm))? @panel.go => {to: t, by: number(n) * 2, unit: mm ?? "cm"}
  | "stack" item:first ("and" item:rest)+ => {items: concat([first], rest), n: count(rest) + 1, neg: -count(rest)}
  | @panel.stop:s => {stop: s}
  | "say" ("hello" | "good" "bye"):w [ "please" ]:p => {w: w, p: p, one: first([w])}
  ;

rule item = ("red" | "blue"):c "one" => {c: c, z: last([c, "z"])};
'''


def test_every_construct_evaluates(tmp_path):
    """Gestures of any kind, symbols, digits, nested optional groups with captures in one branch,
    one-or-more repetitions, operators and the list functions, captured groups and optional parts."""
    grammar = tmp_path / "constructs.cold"
    grammar.write_text(CONSTRUCTS)
    module = import_module_file(build_grammar(str(grammar), str(tmp_path)).module)
    session = module.Session()
    session.feed(Word("move", 0.0))
    update = session.feed(point("location", "l1", 1.0))
    assert update.expected == Expected(words=("by",), symbols=(("panel", "go"),))
    for word in ("by", "5", "mm"):
        update = session.feed(Word(word, 2.0))
    assert update.expected.words == () and update.expected.symbols == (("panel", "go"),)
    update = session.feed(Press("panel", "go", 3.0))
    assert update.frame == Record.of(to=Target("location", "l1"), by=10, unit="mm")
    events = [Word("move", 0.0), point("object", "o1", 1.0), Press("panel", "go", 2.0)]
    assert module.parse(events).frame == Record.of(to=Target("object", "o1"), by=None, unit="cm")
    stacked = module.parse(said("stack red one and blue one and red one")).frame
    assert stacked == Record.of(items=tuple(Record.of(c=c, z="z") for c in ("red", "blue", "red")), n=3, neg=-2)
    assert module.parse([Press("panel", "stop", 0.0)]).frame == Record.of(stop=Symbol("stop"))
    assert module.parse(said("say good bye please")).frame == Record.of(w="good bye", p="please", one="good bye")
    assert module.parse(said("say hello")).frame == Record.of(w="hello", p=None, one="hello")


def test_builds_do_not_depend_on_hash_order(tmp_path):
    """Two processes with different string hashing (as on two machines) write the same bytes."""
    program = ("import sys; from coldc.codegen.grammar_module import build_grammar;"
               " build_grammar(sys.argv[1], sys.argv[2])")
    outputs = []
    for seed in ("1", "2"):
        out = tmp_path / seed
        done = subprocess.run([sys.executable, "-c", program, str(EXAMPLES / "machine_tending.cold"), str(out)],
                              capture_output=True, text=True, env={"PYTHONHASHSEED": seed})
        assert done.returncode == 0, done.stderr
        outputs.append((out / "machine_tending.py").read_bytes())
    assert outputs[0] == outputs[1]


def _random_events(module):
    vocabulary = sorted({word for m in module.GRAMMAR.modalities if m.kind == "words" for word, _ in m.terminals})
    words = st.sampled_from(vocabulary + ["banana", "12", "2.5", ""])
    kinds = st.sampled_from(["object", "location", "machine", "person"])
    event = st.one_of(
        st.builds(Word, words, st.floats(0, 20)),
        st.builds(Gesture, st.sampled_from(["point", "laser"]), st.builds(Target, kinds, st.just("t1")),
                  st.floats(0, 20)),
        st.builds(Press, st.sampled_from(["point", "panel"]), st.just("go"), st.floats(0, 20)),
        st.just("undo"),
    )
    return st.lists(event, max_size=25)


@pytest.mark.parametrize("name", ["pick_and_place", "machine_tending"])
def test_random_event_streams_never_raise_and_undo_restores(frozen_grammars, name):
    module = frozen_grammars[name]

    @settings(max_examples=60)
    @given(_random_events(module))
    def run(events):
        session = module.Session()
        history = [session.current()]
        for event in events:
            if event == "undo":
                update = session.undo()
                if len(history) > 1:
                    history.pop()
                assert (update.expected, update.frame) == (history[-1].expected, history[-1].frame)
                continue
            update = session.feed(event)
            if update.status is ParseStatus.REJECTED:
                # the parse is as it was; only a phrase begun before the rejected event may not go on
                before = history[-1].expected
                assert update.message and replace(update.expected, words=before.words) == before
                assert set(update.expected.words) <= set(before.words)
            else:
                assert (update.status is ParseStatus.COMPLETE) == update.expected.end
                history.append(update)
        module.parse([e for e in events if e != "undo"])

    run()


def test_the_deepest_nesting_the_front_end_accepts_still_compiles(tmp_path):
    """Python refuses source nested about 200 parentheses deep; the front end's depth limit keeps
    generated actions and shapes below that (records are the deepest per COLD level)."""
    group, record = '"z"', "1"
    for i in range(36):
        group = f'("a{i}" | {group})'
    for _ in range(45):
        record = "{a: " + record + "}"
    grammar = tmp_path / "deep.cold"
    grammar.write_text(f'modality speech : words;\nrule r = "go" {group}:w => {{w: w, r: {record}}};\n')
    frame = import_module_file(build_grammar(str(grammar), str(tmp_path)).module).parse(said("go z")).frame
    assert frame["w"] == "z"
    inner = frame["r"]
    for _ in range(45):
        inner = inner["a"]
    assert inner == 1
