"""Spatial resolution: each relation in both frames, compositions, ambiguity, scene files, robustness."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coldrt.cell.cell import Pose
from coldrt.cold.meaning import Record, Relation, RelationKind, Selection, Symbol, Target
from coldrt.diagnostics import DiagnosticError
from coldrt.spatial.references import Outcome, SpatialParameters, relation_score, resolve
from coldrt.spatial.scene import Frame, ObjectScene, Observer, SceneObject
from coldrt.spatial.scene_file import load_scene, scene_from_toml

# The robot sits at the origin facing +x; the viewer stands across the table at x = 1.5 facing -x.
# So the robot's left (+y) is the viewer's right, and "in front of" (towards the observer) is -x for
# the robot and +x for the viewer.
ANCHOR = SceneObject.at("anchor", (0.5, 0.0, 0.0), kind="box", color="red")
AROUND = {
    "plus_y": (0.5, 0.2, 0.0),
    "minus_y": (0.5, -0.2, 0.0),
    "plus_x": (0.7, 0.0, 0.0),
    "minus_x": (0.3, 0.0, 0.0),
    "up": (0.5, 0.0, 0.2),
    "down": (0.5, 0.0, -0.2),
}
SCENE = ObjectScene((ANCHOR, *(SceneObject.at(name, xyz, kind="ball", color="green") for name, xyz in AROUND.items())))

EXPECTED = {
    # relation: (winner in the user frame, winner in the robot frame)
    RelationKind.LEFT_OF: ("minus_y", "plus_y"),
    RelationKind.RIGHT_OF: ("plus_y", "minus_y"),
    RelationKind.IN_FRONT_OF: ("plus_x", "minus_x"),
    RelationKind.BEHIND: ("minus_x", "plus_x"),
    RelationKind.ABOVE: ("up", "up"),
    RelationKind.BELOW: ("down", "down"),
}

RED_ONE = Selection(color=Symbol("red"))


def ball(relation: RelationKind, frame: str | None = None, ref=RED_ONE) -> Selection:
    return Selection(kind=Symbol("ball"), where=Relation(relation, ref, None if frame is None else Symbol(frame)))


@pytest.mark.parametrize("relation", list(EXPECTED))
@pytest.mark.parametrize("frame", ["user", "robot"])
def test_each_relation_picks_the_right_object_in_each_frame(relation, frame):
    result = resolve(ball(relation, frame), SCENE)
    assert result.outcome is Outcome.RESOLVED
    assert result.best.object.name == EXPECTED[relation][0 if frame == "user" else 1]
    assert result.best.reference == ANCHOR


def test_the_default_frame_is_configurable():
    assert resolve(ball(RelationKind.LEFT_OF), SCENE).best.object.name == "minus_y"
    robot_default = SpatialParameters(default_frame=Frame.ROBOT)
    assert resolve(ball(RelationKind.LEFT_OF), SCENE, robot_default).best.object.name == "plus_y"


def test_the_robot_frame_follows_the_robot_base_pose():
    # a base turned by 90° about z faces +y, so its left is -x
    turned = Observer.from_pose(Pose((0.0, 0.0, 0.0), (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))))
    scene = ObjectScene(SCENE.objects, robot=turned)
    assert resolve(ball(RelationKind.LEFT_OF, "robot"), scene).best.object.name == "minus_x"


def test_near_prefers_the_closest_object_in_any_direction():
    scene = ObjectScene((ANCHOR, SceneObject.at("far", (0.5, 0.4, 0.0), kind="ball"),
                   SceneObject.at("close", (0.45, -0.05, 0.05), kind="ball")))
    result = resolve(ball(RelationKind.NEAR), scene)
    assert result.outcome is Outcome.RESOLVED and result.best.object.name == "close"


def test_the_kernels_grade_direction_and_distance():
    observer = Observer((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    on_axis = relation_score(RelationKind.LEFT_OF, (0.0, 0.3, 0.0), (0.0, 0.0, 0.0), observer)
    off_axis = relation_score(RelationKind.LEFT_OF, (0.1, 0.3, 0.0), (0.0, 0.0, 0.0), observer)
    farther = relation_score(RelationKind.LEFT_OF, (0.0, 0.6, 0.0), (0.0, 0.0, 0.0), observer)
    opposite = relation_score(RelationKind.LEFT_OF, (0.0, -0.3, 0.0), (0.0, 0.0, 0.0), observer)
    assert 1.0 > on_axis > off_axis > 0.0
    assert on_axis > farther > 0.0
    assert opposite < 1e-6
    # exactly the documented kernel: exp(-θ²/2σθ²) · exp(-d²/2σd²)
    defaults = SpatialParameters()
    angle = math.atan2(0.1, 0.3)
    expected = (math.exp(-angle**2 / (2 * defaults.direction_width**2))
                * math.exp(-0.1 / (2 * defaults.distance_width**2)))
    assert off_axis == pytest.approx(expected)


def test_round_object_to_the_left_of_the_red_one():
    scene = ObjectScene((
        SceneObject.at("red_box", (0.5, 0.0, 0.0), kind="box", color="red"),
        SceneObject.at("ball_left", (0.5, -0.25, 0.0), kind="ball", shape="round"),
        SceneObject.at("ball_right", (0.5, 0.25, 0.0), kind="ball", shape="round"),
        SceneObject.at("cube_left", (0.5, -0.15, 0.0), kind="box", shape="square"),
    ))
    query = Selection(shape=Symbol("round"), where=Relation(RelationKind.LEFT_OF, Selection(color=Symbol("red"))))
    result = resolve(query, scene)
    assert result.outcome is Outcome.RESOLVED
    assert result.best.object.name == "ball_left"  # the closer cube is not round; the right ball is not left
    assert [c.object.name for c in result.candidates] == ["ball_left"]


def test_an_ambiguous_reference_is_settled_by_the_relation():
    # two red boxes: "red" alone is ambiguous, but only one of them has a cup right in front (user frame: +x)
    scene = ObjectScene((
        SceneObject.at("red_a", (0.4, -0.4, 0.0), kind="box", color="red"),
        SceneObject.at("red_b", (0.4, 0.4, 0.0), kind="box", color="red"),
        SceneObject.at("cup", (0.6, 0.4, 0.0), kind="cup"),
        SceneObject.at("ball", (0.4, 0.0, 0.0), kind="ball"),
    ))
    assert resolve(RED_ONE, scene).outcome is Outcome.AMBIGUOUS
    result = resolve(Selection(color=Symbol("red"), where=Relation(RelationKind.BEHIND, Selection(kind=Symbol("cup")))),
                     scene)
    assert result.outcome is Outcome.RESOLVED and result.best.object.name == "red_b"
    cup = resolve(Selection(kind=Symbol("cup"), where=Relation(RelationKind.IN_FRONT_OF, RED_ONE)), scene)
    assert cup.outcome is Outcome.RESOLVED and cup.best.reference.name == "red_b"


def test_nested_relations_compose():
    # "the ball left of the box that is behind the cup" (user frame)
    scene = ObjectScene((
        SceneObject.at("cup", (0.8, 0.3, 0.0), kind="cup"),
        SceneObject.at("box_behind_cup", (0.5, 0.3, 0.0), kind="box"),
        SceneObject.at("box_elsewhere", (0.5, -0.5, 0.0), kind="box"),
        SceneObject.at("ball_by_the_right_box", (0.5, 0.05, 0.0), kind="ball"),
        SceneObject.at("ball_by_the_other_box", (0.5, -0.75, 0.0), kind="ball"),
    ))
    box = Selection(kind=Symbol("box"), where=Relation(RelationKind.BEHIND, Selection(kind=Symbol("cup"))))
    result = resolve(Selection(kind=Symbol("ball"), where=Relation(RelationKind.LEFT_OF, box)), scene)
    assert result.outcome is Outcome.RESOLVED
    assert result.best.object.name == "ball_by_the_right_box"
    assert result.best.reference.name == "box_behind_cup"


def test_two_equally_good_candidates_are_ambiguous_and_both_are_reported():
    scene = ObjectScene((ANCHOR, SceneObject.at("one", (0.5, -0.2, 0.02), kind="ball"),
                   SceneObject.at("two", (0.5, -0.2, -0.02), kind="ball")))
    result = resolve(ball(RelationKind.LEFT_OF), scene)
    assert result.outcome is Outcome.AMBIGUOUS
    assert result.best is None
    assert {c.object.name for c in result.rivals} == {"one", "two"}


def test_the_ambiguity_margin_is_a_ratio_parameter():
    scene = ObjectScene((ANCHOR, SceneObject.at("near_one", (0.5, -0.2, 0.0), kind="ball"),
                   SceneObject.at("far_one", (0.5, -0.3, 0.0), kind="ball")))
    scores = [c.score for c in resolve(ball(RelationKind.LEFT_OF), scene).candidates]
    ratio = scores[1] / scores[0]
    assert 0.8 < ratio < 1.0  # the default 0.8 calls this ambiguous ...
    assert resolve(ball(RelationKind.LEFT_OF), scene).outcome is Outcome.AMBIGUOUS
    strict = SpatialParameters(ambiguity_ratio=(ratio + 1.0) / 2)  # ... a stricter margin does not
    result = resolve(ball(RelationKind.LEFT_OF), scene, strict)
    assert result.outcome is Outcome.RESOLVED and result.best.object.name == "near_one"


@pytest.mark.parametrize("query, reason", [
    (Selection(color=Symbol("purple")), "no object in the scene matches (color purple)"),
    (ball(RelationKind.LEFT_OF, ref=Selection(kind=Symbol("piano"))), "the reference object cannot be found"),
    (ball(RelationKind.LEFT_OF, "sideways"), "unknown frame of reference #sideways"),
    (Target("object", "box99"), "nothing called 'box99' is in the scene"),
    (Record.of(refers_to=Symbol("last")), "refers to something said earlier"),
    (Selection(color=3), "the color 3 is not a word or symbol"),
    (Selection(where=Record.of(relation=Symbol("on"))), "is not a spatial relation"),
    (42, "does not describe an object"),
])
def test_what_cannot_be_found_says_why(query, reason):
    result = resolve(query, SCENE)
    assert result.outcome is Outcome.NO_MATCH
    assert result.candidates == () and result.best is None
    assert reason in result.reason


def test_nothing_in_the_direction_is_no_match_rather_than_a_poor_guess():
    scene = ObjectScene((ANCHOR, SceneObject.at("right_ball", (0.5, 0.3, 0.0), kind="ball")))
    result = resolve(ball(RelationKind.LEFT_OF), scene)  # user frame: the only ball is on the right
    assert result.outcome is Outcome.NO_MATCH and "below" in result.reason


def test_an_empty_scene_matches_nothing():
    assert resolve(Selection(), ObjectScene()).reason == "the scene has no objects"
    assert resolve(ball(RelationKind.NEAR), ObjectScene()).outcome is Outcome.NO_MATCH


def test_a_pointed_target_resolves_by_name_and_serves_as_reference():
    assert resolve(Target("object", "anchor"), SCENE).best.object == ANCHOR
    result = resolve(ball(RelationKind.ABOVE, ref=Target("object", "anchor")), SCENE)
    assert result.best.object.name == "up"


def test_which_is_reported_as_not_interpreted():
    result = resolve(Selection(kind=Symbol("box"), which=Symbol("second")), SCENE)
    assert result.outcome is Outcome.RESOLVED
    assert result.notes == ("'which' (#second) is not interpreted",)


def test_attribute_words_match_symbols_and_strings_case_insensitively():
    scene = ObjectScene((SceneObject.at("b", (0.0, 0.0, 0.0), kind="Box", color="RED"),))
    assert resolve(Selection(kind="box", color=Symbol("red")), scene).best.object.name == "b"


def test_invalid_values_are_refused_when_built_from_python():
    with pytest.raises(ValueError):
        Observer((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    with pytest.raises(ValueError):
        SceneObject.at("x", (0.0, math.nan, 0.0))
    with pytest.raises(ValueError):
        ObjectScene((SceneObject.at("x", (0, 0, 0)), SceneObject.at("x", (1, 0, 0))))
    with pytest.raises(ValueError):
        SpatialParameters(direction_width=0.0)


SCENE_FILE = """\
[scene]
name = "table"

[viewer]
position = [1.5, 0.0, 1.6]
direction = [-1.0, 0.0, -0.5]

[robot]
position = [0.0, 0.0, 0.0]
direction = [0.0, 1.0, 0.0]

[objects.red_box]
kind = "box"
color = "red"
position = [0.5, 0.0, 0.0]

[objects.ball]
kind = "ball"
shape = "round"
position = [0.5, -0.2, 0.0]
"""


def test_a_scene_file_loads(tmp_path):
    path = tmp_path / "table.toml"
    path.write_text(SCENE_FILE)
    scene = load_scene(path)
    assert scene.name == "table"
    assert [o.name for o in scene.objects] == ["red_box", "ball"]
    assert scene.object("ball").shape == "round" and scene.object("ball").position == (0.5, -0.2, 0.0)
    assert scene.robot == Observer((0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    assert resolve(ball(RelationKind.LEFT_OF, "user"), scene).best.object.name == "ball"


def test_a_scene_file_without_observers_uses_the_documented_defaults():
    scene = scene_from_toml('[objects.a]\nposition = [0, 0, 0]\n', "s.toml")
    assert scene.viewer == ObjectScene().viewer and scene.robot == ObjectScene().robot and scene.name == "s"


@pytest.mark.parametrize("text, line, message", [
    ("[objects.a]\nposition = [0, 0]\n", 2, "objects.a.position must be three numbers"),
    ("[objects.a]\nkind = \"box\"\n", 1, "objects.a needs a position = [x, y, z]"),
    ("[objects.a]\nposition = [0, 0, 0]\ncolour = \"red\"\n", 3, "unknown key 'colour' in objects.a"),
    ("[scene]\nname = \"x\"\n\n[viewer]\ndirection = [0, 0, -1]\n", 5, "viewer.direction needs a horizontal part"),
    ("[objects.a]\nposition = [0, 0, 0]\ncolor = 7\n", 3, "objects.a.color must be a non-empty text"),
    ("[objects]\na = 3\n", 2, "objects.a must be a table"),
    ("[objects.a]\nposition = [0, 0, 0\n", 2, "not valid TOML"),
    ("[robots]\nposition = [0, 0, 0]\n", 1, "unknown key 'robots' in the scene file"),
])
def test_scene_file_mistakes_point_at_their_line(text, line, message):
    with pytest.raises(DiagnosticError) as caught:
        scene_from_toml(text, "bad.toml")
    diagnostic = caught.value.diagnostics[0]
    assert message in diagnostic.message
    assert (diagnostic.span.path, diagnostic.span.line) == ("bad.toml", line)


def test_an_unreadable_scene_file_is_a_diagnostic(tmp_path):
    with pytest.raises(DiagnosticError) as caught:
        load_scene(tmp_path / "missing.toml")
    assert "cannot read" in caught.value.diagnostics[0].message


# --- robustness ------------------------------------------------------------------------------------

# mostly "not said" or words the scene uses, sometimes words it does not know or values of the wrong type
ATTRIBUTE = st.sampled_from([None] * 8 + [Symbol("red"), "green", Symbol("box"), Symbol("ball"), "round",
                             Symbol("large"), 3, ()])
COORDINATE = st.floats(-2.0, 2.0, allow_nan=False)
OBJECTS = st.lists(
    st.builds(lambda i, xyz, kind, color, shape: SceneObject.at(f"o{i}", xyz, kind=kind, color=color, shape=shape),
              st.integers(0, 6), st.tuples(COORDINATE, COORDINATE, COORDINATE),
              st.sampled_from([None, "box", "ball"]), st.sampled_from([None, "red", "green"]),
              st.sampled_from([None, "round"])),
    min_size=1, max_size=6, unique_by=lambda o: o.name)
FRAMES = st.sampled_from([None, Symbol("user"), Symbol("robot"), Symbol("up"), "robot", 1])


def queries(depth: int = 2):
    leaf = st.one_of(st.builds(Target, st.just("object"), st.sampled_from(["o0", "o1", "nowhere"])),
                     st.builds(Selection, kind=ATTRIBUTE, color=ATTRIBUTE, shape=ATTRIBUTE),
                     st.just(Record.of(refers_to=Symbol("last"))), st.none(), st.integers())
    if depth == 0:
        return leaf
    inner = queries(depth - 1)
    relation = st.builds(Relation, st.sampled_from(list(RelationKind)), inner, FRAMES)
    return st.one_of(leaf, relation, st.builds(Selection, kind=ATTRIBUTE, color=ATTRIBUTE, where=relation),
                     st.builds(Selection, where=st.one_of(st.just(7), inner)))


@settings(max_examples=300)
@given(OBJECTS, queries())
def test_resolution_never_raises_and_its_result_is_consistent(objects, query):
    result = resolve(query, ObjectScene(tuple(objects)))
    scores = [c.score for c in result.candidates]
    assert scores == sorted(scores, reverse=True)
    assert all(0.0 <= s <= 1.0 for s in scores)
    if result.outcome is Outcome.NO_MATCH:
        assert not result.candidates and result.reason
    elif result.outcome is Outcome.AMBIGUOUS:
        assert len(result.candidates) >= 2 and scores[1] >= 0.8 * scores[0]
    else:
        assert len(scores) == 1 or scores[1] < 0.8 * scores[0]
    assert all(c.reference is None or c.reference.name != c.object.name for c in result.candidates)
