"""coldc serve without a browser: the page's protocol through CellView, and the server's HTTP and
WebSocket rules (loopback, same-origin, malformed messages) over a real 127.0.0.1 socket."""

from __future__ import annotations

import base64
import http.client
import json
import math

import pytest
from support.paths import ROOT
from support.serve import ServerThread
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from coldc import api
from coldc.commands.serve import CellView, allowed_hosts
from coldrt.planning.gantt import gantt_svg
from coldrt.rapid.reader import read_rapid
from coldrt.sim.camera import project
from coldrt.sim.simulation import location_box
from coldrt.verify.verifier import verify

INSTRUCTION = "then in one of the mills then on the out belt make four of type a".split()


@pytest.fixture(scope="module")
def grammar(example_grammars):
    return example_grammars["machine_tending"].COMPILED


@pytest.fixture
def view(grammar, parallel_cell):
    ticks = iter(range(1000))
    made = CellView(grammar, parallel_cell, clock=lambda: 0.3 * next(ticks))
    yield made
    made.close()


def send(view: CellView, **message) -> list[dict]:
    return view.handle(json.dumps(message))


def lathe_pixel(view: CellView, cell) -> tuple[int, int]:
    lathe = next(location for location in cell.locations if location.name == "lathe")
    x, y, _ = project(view.cameras[view.camera], [location_box(lathe).xyz])[0]
    return int(x), int(y)


def test_an_ambiguous_reference_highlights_its_candidates_and_a_click_chooses(
        parallel_cell, example_grammars, table_scene):
    from coldrt.sim.camera import OBJECT_SIZE

    grammar = example_grammars["pick_and_place"].COMPILED
    ticks = iter(range(1000))
    view = CellView(grammar, parallel_cell, table_scene, clock=lambda: 0.3 * next(ticks))
    try:
        for word in "pick up the red box".split():
            [update] = send(view, type="word", text=word)
        assert [(h["name"], h["role"]) for h in update["highlights"]] == [
            ("red_box", "candidate"), ("red_box2", "candidate")]
        [update] = send(view, type="end")
        assert update["question"]["turn"] == "ambiguous" and update["question"]["options"] == ["red_box", "red_box2"]
        x, y, z = table_scene.object("red_box2").position
        u, v, _ = project(view.cameras["fixed"], [(x, y, z + OBJECT_SIZE)])[0]
        pointed, update = send(view, type="click", x=u, y=v)
        assert pointed["target"] == {"kind": "object", "name": "red_box2"}
        assert update["question"] is None or update["question"]["turn"] != "ambiguous"
        assert ("red_box2", "referred") in [(h["name"], h["role"]) for h in update["highlights"]]
        assert "red_box" not in [h["name"] for h in update["highlights"]]
    finally:
        view.close()


def test_start_shows_the_picture_and_what_may_be_said_first(view):
    picture, update, speech = view.start()
    assert picture["type"] == "view" and picture["camera"] == "fixed" and picture["cameras"] == ["fixed", "gripper"]
    assert base64.b64decode(picture["image"].split(",", 1)[1]) == view.picture().png
    assert update["type"] == "update" and update["status"] == "incomplete"
    assert "take" in update["expected"]["words"]
    assert speech["type"] == "speech"  # whether push-to-talk can be used: tests/commands/test_serve_speech.py


def test_click_points_typed_words_complete_and_confirming_plans(view, parallel_cell):
    for word in "take a part from the feeder put it in this".split():
        send(view, type="word", text=word)
    pointed, update = send(view, type="click", x=lathe_pixel(view, parallel_cell)[0],
                           y=lathe_pixel(view, parallel_cell)[1])
    assert pointed == {"type": "pointed", "target": {"kind": "machine", "name": "lathe"}, "modality": "point"}
    assert [(h["name"], h["role"]) for h in update["highlights"]] == [("lathe", "selected")]
    [update] = send(view, type="word", text="machine")
    assert "then" in update["expected"]["words"] and update["expected"]["hints"]
    assert "stage('lathe')" in update["meaning"]  # the meaning so far, the pointed machine in it
    for word in INSTRUCTION:
        [update] = send(view, type="word", text=word)
    assert update["status"] == "complete" and "stage('lathe')" in update["meaning"]
    # "one of the mills" is a class: its machines are highlighted as soon as it is said
    assert [(h["name"], h["role"]) for h in update["highlights"]] == [("lathe", "selected"), ("lathe", "referred"),
                                                                     ("mill1", "referred"), ("mill2", "referred")]
    [update] = send(view, type="end")
    assert update["question"]["turn"] == "confirm"
    update, plan_message = send(view, type="word", text="yes")
    assert update["accepted"]
    plan = plan_message["plan"]
    expected = api.plan(parallel_cell, view.session.current().task)
    assert plan["makespan"] == expected.makespan
    assert base64.b64decode(plan["gantt"].split(",", 1)[1]).decode() == gantt_svg(
        parallel_cell, expected.schedule, title=f"instruction in {parallel_cell.name}")
    assert plan["verification"]["ok"] and plan["rapid"]["name"].endswith(".mod")
    assert "MODULE" in plan["rapid"]["text"]
    # the path is the verifier's TCP path of that very program, projected; the marks lie on it
    program = read_rapid(plan["rapid"]["text"], plan["rapid"]["name"])
    tcp_path = verify(program, parallel_cell, view.session.current().task).tcp_path
    assert len(tcp_path) > 100
    assert plan["path"] == [pytest.approx(list(p[:2])) for p in project(view.cameras["fixed"], tcp_path)]
    start = next(location for location in parallel_cell.locations if location.name == parallel_cell.start)
    assert plan["marks"][0] == {"op": "pick", "location": "IN",
                                "at": pytest.approx(list(project(view.cameras["fixed"], [start.pose.xyz])[0][:2]))}
    for mark in plan["marks"]:
        assert min(math.dist(mark["at"], p) for p in plan["path"]) < 0.5, mark
    assert {"lathe", "OUT"} <= {mark["location"] for mark in plan["marks"] if mark["op"] == "place"}
    update, plan_message = send(view, type="undo")  # take the "yes" back: the plan goes with it
    assert not update["accepted"] and plan_message == {"type": "plan", "plan": None}


def test_a_click_on_nothing_feeds_no_event(view):
    [reply] = send(view, type="click", x=0, y=0)
    assert reply == {"type": "pointed", "target": None, "message": "nothing to point at there"}
    assert view.session.events == ()


@pytest.mark.parametrize("text, message", [
    ("not json", "not JSON"),
    ("[1, 2]", 'a message is a JSON object with a string "type"'),
    ('{"type": "dance"}', "unknown message type 'dance'"),
    ('{"type": "word"}', 'a word message needs a string "text"'),
    ('{"type": "word", "text": "two words"}', "a word message carries one word, without spaces"),
    ('{"type": "word", "text": " take"}', "a word message carries one word, without spaces"),
    ('{"type": "word", "text": ""}', "a word message carries one word, without spaces"),
    ('{"type": "click", "x": "left", "y": 3}', 'a click message needs a number "x"'),
    ('{"type": "click", "x": 1, "y": true}', 'a click message needs a number "y"'),
    ('{"type": "camera", "name": "roof"}', "no camera 'roof'; the cameras are fixed, gripper"),
])
def test_malformed_messages_get_an_error_and_change_nothing(view, text, message):
    send(view, type="word", text="take")
    before = view.session.current()
    [reply] = view.handle(text)
    assert reply["type"] == "error" and reply["message"].startswith(message)
    assert view.session.current() == before


def test_switching_camera_sends_the_gripper_picture(view):
    fixed = view.start()[0]["image"]
    picture, update, plan = send(view, type="camera", name="gripper")
    assert picture["camera"] == "gripper" and picture["image"] != fixed
    assert base64.b64decode(picture["image"].split(",", 1)[1]) == view.picture().png
    assert update["type"] == "update" and plan == {"type": "plan", "plan": None}


def test_undo_and_reset_go_back(view):
    send(view, type="word", text="take")
    [update] = send(view, type="undo")
    assert view.session.events == () and "take" in update["expected"]["words"]
    send(view, type="word", text="take")
    update, plan = send(view, type="reset")
    assert view.session.events == () and plan["plan"] is None


# -- the server over a socket --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def server(grammar, parallel_cell):
    running = ServerThread(grammar, parallel_cell)
    yield running
    running.stop()


def test_allowed_hosts_on_loopback_and_elsewhere():
    assert allowed_hosts("127.0.0.1", 8) == {"127.0.0.1:8", "localhost:8"}
    assert allowed_hosts("192.168.1.5", 8) == {"192.168.1.5:8"}
    assert allowed_hosts("::1", 8) == {"[::1]:8", "127.0.0.1:8", "localhost:8"}


def _get(port: int, path: str, host: str | None = None) -> tuple[int, bytes, str | None]:
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        connection.request("GET", path, headers={"Host": host or f"127.0.0.1:{port}"})
        response = connection.getresponse()
        return response.status, response.read(), response.getheader("Content-Type")
    finally:
        connection.close()


def test_the_page_and_its_assets_come_from_the_package(server):
    status, body, content_type = _get(server.port, "/")
    assert status == 200 and content_type.startswith("text/html") and b'src="/app.js"' in body
    for path, kind in (("/app.js", "text/javascript"), ("/talk.js", "text/javascript"),
                       ("/pcm-worklet.js", "text/javascript"), ("/style.css", "text/css")):
        status, body, content_type = _get(server.port, path)
        assert status == 200 and content_type.startswith(kind) and body
    assert _get(server.port, "/../pyproject.toml")[0] == 404
    assert _get(server.port, "/secret")[0] == 404


def test_a_foreign_host_header_is_refused(server):
    assert _get(server.port, "/", host=f"evil.example:{server.port}")[0] == 403


@pytest.mark.parametrize("origin", [None, "http://evil.example", "http://127.0.0.1:1"])
def test_cross_origin_websockets_are_refused(server, origin):
    with pytest.raises(InvalidStatus) as refused:
        connect(f"ws://127.0.0.1:{server.port}/ws", origin=origin, proxy=None, open_timeout=10)
    assert refused.value.response.status_code == 403


def test_same_origin_websocket_talks_and_survives_bad_messages(server):
    with connect(f"ws://127.0.0.1:{server.port}/ws", origin=f"http://127.0.0.1:{server.port}", proxy=None,
                 open_timeout=10) as websocket:
        assert json.loads(websocket.recv(timeout=30))["type"] == "view"
        assert json.loads(websocket.recv(timeout=30))["type"] == "update"
        assert json.loads(websocket.recv(timeout=30))["type"] == "speech"
        websocket.send("{broken")
        assert json.loads(websocket.recv(timeout=30))["type"] == "error"
        websocket.send(bytes(320))  # binary frames are audio, and only while push-to-talk is held
        assert json.loads(websocket.recv(timeout=30))["message"].startswith("audio frames come only between")
        websocket.send(json.dumps({"type": "word", "text": "take"}))
        update = json.loads(websocket.recv(timeout=30))
        assert update["type"] == "update" and update["status"] != "rejected" and "a" in update["expected"]["words"]


# -- the command ----------------------------------------------------------------------------------------------


def test_serve_reports_a_grammar_mistake_with_its_position(tmp_path):
    from click.testing import CliRunner

    from coldc.commands.cli import main

    grammar = tmp_path / "broken.cold"
    grammar.write_text("grammar g;\nmodality x : words\n", encoding="utf-8")
    result = CliRunner().invoke(main, ["serve", str(grammar), "--cell", str(ROOT / "cells" / "parallel.toml")])
    assert result.exit_code == 1
    assert f"{grammar}:2:" in result.output and "Traceback" not in result.output


def test_serve_says_when_the_port_is_taken():
    import socket

    from click.testing import CliRunner

    from coldc.commands.cli import main

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = CliRunner().invoke(main, ["serve", str(ROOT / "examples" / "machine_tending.cold"),
                                           "--cell", str(ROOT / "cells" / "parallel.toml"), "--port", str(port)])
    assert result.exit_code == 1
    assert f"error: cannot listen on 127.0.0.1:{port}" in result.output
