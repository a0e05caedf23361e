"""`coldc serve`: a local web page for instructing the cell by speaking, typing and clicking on its camera.

One browser connection is one :class:`CellView`: its own dialog session, its own PyBullet scene of
the cell and its cameras, its own speech recogniser. The page sends small JSON messages over a
WebSocket (a typed word, a click on the picture, the end of an utterance, undo, reset, a camera
switch, the press and release of push-to-talk) and, while the button is held, binary frames of
16 kHz PCM (:mod:`coldc.commands.push_to_talk`); :meth:`CellView.handle` turns each into events for
:class:`coldrt.dialog.dialog.DialogSession` and answers with what the page draws: the
update's hints and meaning, overlays projected with the camera's own matrices
(:mod:`coldrt.sim.camera`), and, once an instruction is confirmed, POPStar's schedule as a Gantt chart,
the RAPID module and its PyBullet verification. ``CellView`` knows nothing of the network, so the
whole exchange is tested without a browser; :func:`run_server` only carries the messages.

Server: the ``websockets`` package serves both the page (HTTP GET through ``process_request``) and
the WebSocket on one port, with no other dependency (docs/serve.md says why). The server binds to
127.0.0.1 unless told otherwise and accepts a WebSocket only from a page it served itself (the
``Origin`` header must name this server, and the ``Host`` header must be one of its own names).
"""

from __future__ import annotations

import asyncio
import base64
import http
import json
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources

from coldc.commands.push_to_talk import AudioProblem, PushToTalk, Spoken, ending_message, starting_message
from coldrt.cell.cell import Cell
from coldrt.cell.schedule import GIVING_OPS, TAKING_OPS, Schedule
from coldrt.cell.task import Task
from coldrt.cold.compiled import CompiledGrammar
from coldrt.cold.events import Gesture, Word
from coldrt.cold.meaning import Record, RouteStage, Selection, Symbol, Target, Value
from coldrt.diagnostics import DiagnosticError
from coldrt.dialog.dialog import DialogSession, DialogUpdate, Status
from coldrt.dialog.session_file import render, show
from coldrt.sim.camera import (
    Camera,
    Picture,
    Vector,
    fixed_camera,
    gripper_camera,
    location_corners,
    object_corners,
    outline_polygon,
    place_objects,
    project,
    take_picture,
    target_at,
    view_pose,
    work_position,
)
from coldrt.sim.simulation import Scene as CellScene
from coldrt.spatial.landmarks import machine_class
from coldrt.spatial.references import Outcome
from coldrt.spatial.scene import ObjectScene
from coldrt.speech.cell_names import names_of_places

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
WEBSOCKET_PATH = "/ws"
MAX_MESSAGE_BYTES = 64 * 1024
ASSETS = {"/": ("index.html", "text/html; charset=utf-8"),
          "/app.js": ("app.js", "text/javascript; charset=utf-8"),
          "/talk.js": ("talk.js", "text/javascript; charset=utf-8"),
          "/pcm-worklet.js": ("pcm-worklet.js", "text/javascript; charset=utf-8"),
          "/style.css": ("style.css", "text/css; charset=utf-8")}
_HANDLING = {**dict.fromkeys(TAKING_OPS, "pick"), **dict.fromkeys(GIVING_OPS, "place")}  # how the page marks each


class BadMessage(ValueError):
    """A message from the page that is not one of the protocol's (docs/serve.md §Protocol)."""


@dataclass(frozen=True)
class PlanView:
    """What the page shows after planning: the chart, the files, the path drawn over each camera."""

    task: Task
    schedule: Schedule
    gantt_svg: str
    rapid: str
    rapid_name: str
    verification: dict
    tcp_path: tuple[Vector, ...]  # the TCP along the program's motions, as the verifier sampled them
    handling: tuple[tuple[str, str], ...]  # (pick or place, location), in order


class CellView:
    """One page's state: the dialog session, the simulated cell, the cameras, push-to-talk and the last plan.

    ``clock`` gives event times in seconds (default: since the view was made), so tests are exact; it
    is the time base of typed words, clicks and the audio of every utterance alike.
    """

    def __init__(self, grammar: CompiledGrammar, cell: Cell, objects: ObjectScene | None = None,
                 clock: Callable[[], float] | None = None):
        self.grammar = grammar
        self.cell = cell
        self.session = DialogSession(grammar, scene=objects, cell=cell)
        self.scene = CellScene(cell)
        self._objects = place_objects(self.scene, objects) if objects is not None else {}
        self.q = view_pose(self.scene)
        cameras = (fixed_camera(self.scene), gripper_camera(self.scene, self.q))
        self.cameras = {camera.name: camera for camera in cameras}
        self.camera = "fixed"
        self._pictures: dict[str, Picture] = {}
        self._locations = {location.name: location for location in cell.locations if location.pose is not None}
        self._boxes: dict[str, tuple[Vector, ...]] = {  # what a highlight outlines, by the name it is referred by
            **{o.name: object_corners(o) for o in self._objects.values()},
            **{place.name: location_corners(place) for place in self._locations.values() if place.size is not None},
        }
        self._selected: Target | None = None
        self._plan: PlanView | None = None
        self.microphone = PushToTalk(grammar, names_of_places(cell, objects))  # what the recogniser adds
        started = time.monotonic()
        self._clock = clock or (lambda: time.monotonic() - started)

    def close(self) -> None:
        self.scene.close()

    # -- the protocol ------------------------------------------------------------------------------

    def start(self) -> list[dict]:
        """The first messages a page gets: the picture, the session's state before any event, and
        whether it can be spoken to."""
        unavailable = self.microphone.unavailable()
        return [self._view_message(), self._update_message(self.session.current()),
                {"type": "speech", "available": unavailable is None, "message": unavailable}]

    def handle(self, text: str | bytes) -> list[dict]:
        """The replies to one message (a binary one is audio); a malformed one gets an ``error`` reply
        and changes nothing."""
        try:
            if isinstance(text, bytes):
                return self._spoken(self.microphone.audio(text))
            return self._dispatch(_parse(text))
        except (BadMessage, AudioProblem) as error:
            return [{"type": "error", "message": str(error)}]

    def _dispatch(self, message: dict) -> list[dict]:
        kind = message["type"]
        if kind == "word":
            word = _string(message, "text")
            if not word or any(c.isspace() for c in word):
                raise BadMessage("a word message carries one word, without spaces")
            return self._after(self.session.feed(Word(word, self._clock())))
        if kind == "click":
            return self._click(_integer(message, "x"), _integer(message, "y"))
        if kind == "end":
            return self._after(self.session.end())
        if kind == "undo":
            return self._after(self.session.undo())
        if kind == "talk":
            unpronounceable = self.microphone.press(self._clock())
            return [{"type": "listening", "active": True, "reason": None,
                     "message": starting_message(unpronounceable)}]
        if kind == "release":
            return self._spoken(self.microphone.release())
        if kind == "reset":
            self._selected, self._plan = None, None
            dropped = self._spoken(self.microphone.reset())
            return [*dropped, self._update_message(self.session.reset()), self._plan_message()]
        if kind == "camera":
            name = _string(message, "name")
            if name not in self.cameras:
                raise BadMessage(f"no camera {name!r}; the cameras are {', '.join(sorted(self.cameras))}")
            self.camera = name
            return [self._view_message(), self._update_message(self.session.current()), self._plan_message()]
        raise BadMessage(f"unknown message type {kind!r}")

    def _click(self, x: int, y: int) -> list[dict]:
        target = target_at(self.picture(), x, y)
        if target is None:
            return [{"type": "pointed", "target": None, "message": "nothing to point at there"}]
        modality = self._modality_for(target.kind)
        if modality is None:
            return [{"type": "pointed", "target": _target_json(target),
                     "message": f"the grammar has no gesture pointing at a {target.kind}"}]
        self._selected = target
        update = self.session.feed(Gesture(modality, target, self._clock()))
        return [{"type": "pointed", "target": _target_json(target), "modality": modality}, *self._after(update)]

    def _after(self, update: DialogUpdate) -> list[dict]:
        """The update's message, then (re)planning when it carries a confirmed instruction's task, or
        taking the plan away when the instruction it belonged to is no longer the confirmed one."""
        replies = [self._update_message(update)]
        if not update.accepted and self._plan is not None:
            self._plan = None
            replies.append(self._plan_message())
        if update.accepted and update.task is not None and (self._plan is None or self._plan.task != update.task):
            from coldrt.planning.planner import BudgetExhausted, Infeasible

            try:
                self._plan = make_plan(self.cell, update.task)
            except (Infeasible, BudgetExhausted) as problem:
                self._plan = None
                replies.append({"type": "error", "message": f"the instruction cannot be planned: {problem}"})
            except DiagnosticError as problem:
                self._plan = None
                replies.append({"type": "error", "message": "the schedule cannot be emitted: "
                                + "; ".join(d.message for d in problem.diagnostics)})
            replies.append(self._plan_message())
        return replies

    def _spoken(self, spoken: Spoken) -> list[dict]:
        """Each word heard, then the session's update after it; at the end of an utterance with words
        in it, the session's end of utterance as after Enter."""
        replies: list[dict] = []
        for word in spoken.words:
            replies.append({"type": "heard", "text": word.text, "start": round(word.start, 3),
                            "end": round(word.finish, 3), "confidence": word.confidence})
            replies += self._after(self.session.feed(word))
        if spoken.ended is not None:
            if spoken.heard_any and spoken.ended != "reset":
                replies += self._after(self.session.end())
            replies.append({"type": "listening", "active": False, "reason": spoken.ended,
                            "message": ending_message(spoken)})
        return replies

    def _modality_for(self, kind: str) -> str | None:
        """The first gesture modality of the grammar that points at targets of ``kind``."""
        return next((m.name for m in self.grammar.description.modalities
                     if m.kind == "gesture" and kind in m.values), None)

    # -- what the page draws ---------------------------------------------------------------------------

    def picture(self) -> Picture:
        if self.camera not in self._pictures:
            self._pictures[self.camera] = take_picture(self.scene, self.cameras[self.camera], self.q, self._objects)
        return self._pictures[self.camera]

    def _view_message(self) -> dict:
        picture = self.picture()
        return {"type": "view", "camera": self.camera, "cameras": sorted(self.cameras),
                "width": picture.camera.width, "height": picture.camera.height,
                "image": "data:image/png;base64," + base64.b64encode(picture.png).decode("ascii")}

    def _update_message(self, update: DialogUpdate) -> dict:
        camera = self.cameras[self.camera]
        referred = sorted(_names_in(update.frame, self.cell)
                          | {name for _, value in update.partial for name in _names_in(value, self.cell)}
                          | {name for r in update.references if r.outcome is Outcome.RESOLVED for name in r.objects})
        candidates = sorted({name for reference in update.ambiguous for name in reference.objects}
                            | set(update.question.options if update.question else ()))
        highlights = []
        if self._selected is not None:
            highlights += self._highlights([self._selected.name], "selected", camera)
        highlights += self._highlights(referred, "referred", camera)
        highlights += self._highlights(candidates, "candidate", camera)
        question = update.question
        expected = update.expected
        return {
            "type": "update",
            "status": update.status.value,
            "accepted": update.accepted,
            "message": update.message,
            "feedback": list(update.feedback),
            "notes": list(update.notes),  # "(skipped 'please')", "(replaced 'the lathe')"
            "ignored": list(update.ignored),  # the stretches not understood, until the command is done
            "question": None if question is None else {"turn": question.turn, "text": question.text,
                                                       "options": list(question.options)},
            "expected": {"words": list(expected.words), "gestures": [f"{m}<{k}>" for m, k in expected.gestures],
                         "digits": expected.digits, "end": expected.end, "hints": list(expected.hints)},
            "meaning": show(update.frame) if update.frame is not None else
            "; ".join(f"{rule} = {show(value)}" for rule, value in update.partial
                      if update.status is not Status.REJECTED),
            "text": render(update),
            "highlights": highlights,
        }

    def _highlights(self, names: list[str], role: str, camera: Camera) -> list[dict]:
        return [{"name": name, "role": role, "polygon": [list(p) for p in outline_polygon(camera, self._boxes[name])]}
                for name in names if name in self._boxes]

    def _plan_message(self) -> dict:
        if self._plan is None:
            return {"type": "plan", "plan": None}
        plan = self._plan
        camera = self.cameras[self.camera]
        path = project(camera, plan.tcp_path)
        marks = project(camera, [work_position(self._locations[name]) for _, name in plan.handling])
        return {
            "type": "plan",
            "plan": {
                "makespan": plan.schedule.makespan,
                "path": [None if p is None else [p[0], p[1]] for p in path],
                "marks": [{"op": op, "location": name, "at": None if p is None else [p[0], p[1]]}
                          for (op, name), p in zip(plan.handling, marks)],
                "gantt": "data:image/svg+xml;base64,"
                         + base64.b64encode(plan.gantt_svg.encode("utf-8")).decode("ascii"),
                "rapid": {"name": plan.rapid_name, "text": plan.rapid},
                "verification": {"ok": plan.verification["ok"], "text": json.dumps(plan.verification, indent=2)},
            },
        }


def make_plan(cell: Cell, task: Task) -> PlanView:
    """Plan a confirmed task with POPStar, chart it, emit its RAPID module and verify it in PyBullet."""
    from coldc import api
    from coldrt.planning.gantt import gantt_svg

    result = api.plan(cell, task)
    program = api.emit(cell, task, result.schedule)
    report = api.verify(program, cell, task)
    robot = result.schedule.robot_actions()
    handling = tuple((_HANDLING[a.op], a.location) for a in robot if a.op in _HANDLING and a.location is not None)
    return PlanView(task, result.schedule, gantt_svg(cell, result.schedule, title=f"{task.name} in {cell.name}"),
                    program.text, f"{program.module}.mod", report.as_dict(), report.tcp_path, handling)


# -- reading messages -------------------------------------------------------------------------------------


def _parse(text: str) -> dict:
    try:
        message = json.loads(text)
    except ValueError as error:
        raise BadMessage(f"not JSON: {error}") from None
    if not isinstance(message, dict) or not isinstance(message.get("type"), str):
        raise BadMessage('a message is a JSON object with a string "type"')
    return message


def _string(message: dict, key: str) -> str:
    value = message.get(key)
    if not isinstance(value, str):
        raise BadMessage(f'a {message["type"]} message needs a string "{key}"')
    return value


def _integer(message: dict, key: str) -> int:
    value = message.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != value or abs(value) > 1e6:
        raise BadMessage(f'a {message["type"]} message needs a number "{key}"')
    return math.floor(value)


def _target_json(target: Target) -> dict:
    return {"kind": target.kind, "name": target.name}


def _names_in(value: Value, cell: Cell) -> set[str]:
    """Every name a meaning mentions (targets, symbols, strings), for highlighting what it refers to;
    a route stage's class ("one of the mills") stands for its machines, as the landmarks stage
    expands it in ``cell``."""
    if isinstance(value, Target):
        return {value.name}
    if isinstance(value, Symbol):
        return {value.name}
    if isinstance(value, str):
        return {value}
    if isinstance(value, tuple):
        return set().union(*(_names_in(item, cell) for item in value))
    if isinstance(value, Record):
        return set().union(*(_names_in(item, cell) for _, item in value.entries))
    if isinstance(value, RouteStage):
        named = set().union(*(_names_in(machine, cell) for machine in value.machines))
        return {found for name in named for found in (machine_class(cell, name) or (name,))}
    if isinstance(value, Selection):
        return _names_in(value.name, cell)
    return set()


# -- the server --------------------------------------------------------------------------------------------


def _asset(name: str) -> bytes:
    return resources.files("coldc.commands.web").joinpath(name).read_bytes()


def allowed_hosts(host: str, port: int) -> frozenset[str]:
    """The Host header values this server answers to: its own address, and localhost on loopback."""
    names = {host}
    if host in ("127.0.0.1", "localhost", "::1"):
        names |= {"127.0.0.1", "localhost"}
    return frozenset(f"[{name}]:{port}" if ":" in name else f"{name}:{port}" for name in names)


async def run_server(grammar: CompiledGrammar, cell: Cell, objects: ObjectScene | None = None, *,
                     host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                     ready: Callable[[int], None] | None = None, stop: asyncio.Future | None = None) -> None:
    """Serve the page and its WebSocket until ``stop`` is done (forever without it); ``ready`` gets
    the bound port (useful with ``port=0``, a free one)."""
    from websockets.asyncio.server import serve
    from websockets.datastructures import Headers
    from websockets.http11 import Response

    bound: dict[str, frozenset[str]] = {}
    simulation = threading.Lock()  # PyBullet is not safe across threads: one view works at a time

    async def in_worker(function, *args):
        def locked():
            with simulation:
                return function(*args)
        return await asyncio.to_thread(locked)

    def respond(status: http.HTTPStatus, body: bytes, content_type: str) -> Response:
        headers = Headers({"Content-Type": content_type, "Content-Length": str(len(body)),
                           "Cache-Control": "no-store", "X-Content-Type-Options": "nosniff",
                           "Content-Security-Policy": "default-src 'self'; img-src 'self' data: blob:; "
                                                      "connect-src 'self'; frame-ancestors 'none'"})
        return Response(status.value, status.phrase, headers, body)

    def process_request(connection, request) -> Response | None:
        hosts = bound["hosts"]
        if request.headers.get("Host") not in hosts:
            return respond(http.HTTPStatus.FORBIDDEN, b"unknown Host\n", "text/plain; charset=utf-8")
        path = request.path.split("?", 1)[0]
        if path == WEBSOCKET_PATH:
            if request.headers.get("Origin") not in {f"http://{h}" for h in hosts}:
                return respond(http.HTTPStatus.FORBIDDEN, b"cross-origin WebSocket refused\n",
                               "text/plain; charset=utf-8")
            return None
        if path not in ASSETS:
            return respond(http.HTTPStatus.NOT_FOUND, b"not found\n", "text/plain; charset=utf-8")
        name, content_type = ASSETS[path]
        return respond(http.HTTPStatus.OK, _asset(name), content_type)

    async def conversation(connection) -> None:
        view = await in_worker(CellView, grammar, cell, objects)
        try:
            for reply in await in_worker(view.start):
                await connection.send(json.dumps(reply))
            async for message in connection:
                for reply in await in_worker(view.handle, message):
                    await connection.send(json.dumps(reply))
        finally:
            await in_worker(view.close)

    async with serve(conversation, host, port, process_request=process_request,
                     max_size=MAX_MESSAGE_BYTES) as server:
        actual = server.sockets[0].getsockname()[1]
        bound["hosts"] = allowed_hosts(host, actual)
        if ready is not None:
            ready(actual)
        await (stop if stop is not None else asyncio.get_running_loop().create_future())


def serve_forever(grammar: CompiledGrammar, cell: Cell, objects: ObjectScene | None = None, *,
                  host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                  ready: Callable[[int], None] | None = None) -> None:
    """Run the server in this thread until interrupted (Ctrl-C)."""
    try:
        asyncio.run(run_server(grammar, cell, objects, host=host, port=port, ready=ready))
    except KeyboardInterrupt:
        pass
