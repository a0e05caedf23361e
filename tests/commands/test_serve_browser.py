"""End to end through a real browser: `coldc serve`'s page in Debian's headless Chromium, driven by
Playwright (never `playwright install`: .ci/run installs the chromium package instead).

The server runs in a thread on a free 127.0.0.1 port and is stopped at the end. The first test points
at the lathe by clicking the camera picture, types an instruction word by word, reads the hints and
the highlight, confirms, and finds the plan overlay and the Gantt chart. The speech tests give
Chromium a fake microphone playing the bundled WAV of the demo instruction (with silence after it;
Chromium loops the file), hold push-to-talk and read the heard words and the task. Screenshots of
each step go to tests/artifacts/browser/ (gitignored; the README names it).
"""

from __future__ import annotations

import wave
from pathlib import Path

import pytest
from support.paths import ARTIFACTS, EXAMPLES
from support.recognition import MISHEARD
from support.serve import ServerThread

CHROMIUM = Path("/usr/bin/chromium")
SCREENSHOTS = ARTIFACTS / "browser"
QUIET = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run", "--disable-quic"]
FAKE_MICROPHONE = ["--use-fake-ui-for-media-stream", "--use-fake-device-for-media-stream"]
SPOKEN = ("take a part from the feeder put it in the lathe then in one of the mills then on the out belt "
          "make four of type a")

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium is absent (.ci/run installs "
                                "Debian's chromium package; run `apt-get install -y chromium`)")
playwright_api = pytest.importorskip("playwright.sync_api", reason="playwright is in the test extra")


@pytest.fixture(scope="module")
def served(example_grammars, parallel_cell):
    server = ServerThread(example_grammars["machine_tending"].COMPILED, parallel_cell)
    yield server, parallel_cell
    server.stop()


@pytest.fixture(scope="module")
def playwright():
    with playwright_api.sync_playwright() as running:
        yield running


@pytest.fixture(scope="module")
def browser(playwright):
    chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=QUIET)
    yield chromium
    chromium.close()


@pytest.fixture(scope="module")
def speaking_browser(playwright, tmp_path_factory):
    """Chromium whose microphone plays the demo instruction: half a second of silence, the words
    (examples/speech/demo_instruction.wav), then 8 s of silence, so that the recogniser's silence
    detection ends the utterance long before Chromium starts the file again."""
    recording = tmp_path_factory.mktemp("microphone") / "demo_instruction_then_silence.wav"
    with wave.open(str(EXAMPLES / "speech" / "demo_instruction.wav"), "rb") as source:
        rate, width, words = source.getframerate(), source.getsampwidth(), source.readframes(source.getnframes())
    with wave.open(str(recording), "wb") as padded:
        padded.setnchannels(1)
        padded.setsampwidth(width)
        padded.setframerate(rate)
        padded.writeframes(bytes(rate // 2 * width) + words + bytes(8 * rate * width))
    chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True,
                                          args=[*QUIET, *FAKE_MICROPHONE,
                                                f"--use-file-for-fake-audio-capture={recording}"])
    yield chromium
    chromium.close()


def lathe_pixel(cell) -> tuple[float, float]:
    """Where the lathe's box centre falls on the fixed camera's picture (the mask is checked to agree
    in tests/test_camera.py)."""
    from coldrt.sim.camera import fixed_camera, project
    from coldrt.sim.simulation import Scene, location_box

    lathe = next(location for location in cell.locations if location.name == "lathe")
    with Scene(cell) as scene:
        x, y, _ = project(fixed_camera(scene), [location_box(lathe).xyz])[0]
    return x, y


def test_point_type_confirm_and_see_the_plan(served, browser):
    server, cell = served
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page = browser.new_page(viewport={"width": 1300, "height": 1000})
    page.goto(f"http://127.0.0.1:{server.port}/")
    expect = playwright_api.expect
    expect(page.locator("#connection")).to_have_attribute("data-state", "open")
    expect(page.locator("#picture")).to_have_attribute("src", _starts_with("data:image/png;base64,"))
    expect(page.locator("#expected")).to_contain_text("take")
    page.screenshot(path=str(SCREENSHOTS / "1-loaded.png"))

    words = page.locator("#words")
    words.press_sequentially("take a part from the feeder put it in this ")
    expect(page.locator("#meaning")).to_contain_text("a part from the feeder")
    expect(page.locator("#expected")).to_contain_text("machine")  # the hint while typing
    x, y = lathe_pixel(cell)
    page.locator("#picture").click(position={"x": x, "y": y})
    expect(page.locator("#pointed")).to_have_text("pointed at machine lathe")
    words.press_sequentially("machine ")
    expect(page.locator("#overlay polygon.selected[data-name='lathe']")).to_have_count(1)
    expect(page.locator("#expected")).to_contain_text("then")
    page.screenshot(path=str(SCREENSHOTS / "2-pointed-and-typing.png"))

    words.press_sequentially("then in one of the mills then on the out belt make four of type a")
    words.press("Enter")
    expect(page.locator("#question")).to_contain_text("I will make 4 parts of type A")
    expect(page.locator("#overlay polygon.referred[data-name='lathe']")).to_have_count(1)
    page.screenshot(path=str(SCREENSHOTS / "3-confirm.png"))

    words.press_sequentially("yes")
    words.press("Enter")
    expect(page.locator("#plan-panel")).to_be_visible(timeout=30_000)
    expect(page.locator("#status")).to_contain_text("accepted")
    expect(page.locator("#gantt")).to_have_attribute("src", _starts_with("data:image/svg+xml;base64,"))
    expect(page.locator("#verdict")).to_have_text("verified: PASS")
    expect(page.locator("#rapid-link")).to_have_attribute("download", _ends_with(".mod"))
    expect(page.locator("#overlay polyline.path")).to_have_count(1)
    drawn = page.locator("#overlay polyline.path").get_attribute("points").split()
    assert len(drawn) > 100, "the path overlay should follow the arm's motion, not join a few locations"
    expect(page.locator("#overlay circle.pick[data-location='IN']").first).to_be_attached()
    expect(page.locator("#overlay circle.place[data-location='lathe']").first).to_be_attached()
    gantt_width = page.locator("#gantt").evaluate("image => image.naturalWidth")
    assert gantt_width > 0, "the Gantt chart image did not load"
    page.screenshot(path=str(SCREENSHOTS / "4-planned.png"), full_page=True)
    page.close()


def test_a_malformed_message_gets_an_error_and_the_session_goes_on(served, browser):
    server, _ = served
    page = browser.new_page()
    page.goto(f"http://127.0.0.1:{server.port}/")
    expect = playwright_api.expect
    expect(page.locator("#connection")).to_have_attribute("data-state", "open")
    page.evaluate("socket.send('this is not JSON')")
    expect(page.locator("#error")).to_contain_text("not JSON")
    page.locator("#words").press_sequentially("take ")
    expect(page.locator("#error")).to_be_empty()  # the word's update came, and cleared the error
    expect(page.locator("#status")).not_to_have_text("rejected")
    expect(page.locator("#expected")).to_contain_text("a")
    page.close()


def test_the_gripper_camera_can_be_chosen(served, browser):
    server, _ = served
    page = browser.new_page()
    page.goto(f"http://127.0.0.1:{server.port}/")
    expect = playwright_api.expect
    expect(page.locator("button[data-camera='fixed']")).to_have_attribute("aria-pressed", "true")
    fixed = page.locator("#picture").get_attribute("src")
    page.locator("button[data-camera='gripper']").click()
    expect(page.locator("button[data-camera='gripper']")).to_have_attribute("aria-pressed", "true")
    assert page.locator("#picture").get_attribute("src") != fixed
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOTS / "5-gripper-camera.png"))
    page.close()


def _starts_with(prefix: str):
    import re

    return re.compile("^" + re.escape(prefix))


def _ends_with(suffix: str):
    import re

    return re.compile(re.escape(suffix) + "$")


def _open(browser, server) -> object:
    page = browser.new_page(viewport={"width": 1300, "height": 1000})
    page.goto(f"http://127.0.0.1:{server.port}/")
    playwright_api.expect(page.locator("#talk")).to_be_enabled()  # the server said the grammar can be spoken to
    return page


def _heard(page) -> list[str]:
    return page.locator("#transcript .heard").all_text_contents()


@MISHEARD
def test_hold_to_talk_speaks_the_instruction_and_confirming_plans_it(served, speaking_browser):
    server, _ = served
    page = _open(speaking_browser, server)
    expect = playwright_api.expect
    page.locator("#talk").hover()
    page.mouse.down()
    expect(page.locator("#talk")).to_have_attribute("aria-pressed", "true")
    expect(page.locator("#talk-status")).to_have_text("listening… release to end the utterance")
    expect(page.locator("#meaning")).to_contain_text("a part from the feeder")  # while still speaking
    page.screenshot(path=str(SCREENSHOTS / "6-speaking.png"))
    # the whole instruction, then the confirmation (after the pause, or after the release below)
    expect(page.locator("#transcript .heard")).to_have_count(len(SPOKEN.split()), timeout=20_000)
    page.mouse.up()
    expect(page.locator("#talk")).to_have_attribute("aria-pressed", "false")
    assert " ".join(_heard(page)) == SPOKEN
    confidences = [float(c) for c in page.locator("#transcript .heard").evaluate_all(
        "words => words.map((w) => w.dataset.confidence)")]
    assert all(0 <= c <= 1 for c in confidences)
    expect(page.locator("#question")).to_contain_text("I will make 4 parts of type A")
    page.screenshot(path=str(SCREENSHOTS / "7-heard-and-asked.png"))

    page.locator("#words").press_sequentially("yes")
    page.locator("#words").press("Enter")
    expect(page.locator("#plan-panel")).to_be_visible(timeout=30_000)
    expect(page.locator("#verdict")).to_have_text("verified: PASS")
    # the task: the parts go through the lathe, then one of the mills, then out
    expect(page.locator("#overlay circle.place[data-location='lathe']").first).to_be_attached()
    mills = page.locator("#overlay circle.place[data-location='mill1'], #overlay circle.place[data-location='mill2']")
    expect(mills.first).to_be_attached()
    expect(page.locator("#overlay circle.place[data-location='OUT']")).to_have_count(4)
    page.screenshot(path=str(SCREENSHOTS / "8-spoken-and-planned.png"), full_page=True)
    page.close()


@MISHEARD
def test_the_space_bar_talks_outside_the_text_box_and_types_inside_it(served, speaking_browser):
    server, _ = served
    page = _open(speaking_browser, server)
    expect = playwright_api.expect
    words = page.locator("#words")
    words.press_sequentially("take ")  # a space in the text box types
    expect(page.locator("#transcript .typed")).to_have_text(["take"])
    expect(page.locator("#talk")).to_have_attribute("aria-pressed", "false")
    words.press("Backspace")
    page.locator("#reset").click()
    expect(page.locator("#transcript li")).to_have_count(0)
    page.locator("h1").click()  # the focus leaves the text box
    page.keyboard.down(" ")
    expect(page.locator("#talk")).to_have_attribute("aria-pressed", "true")
    expect(page.locator("#transcript .heard").nth(2)).to_be_attached(timeout=20_000)
    page.keyboard.up(" ")
    expect(page.locator("#talk")).to_have_attribute("aria-pressed", "false")
    # the utterance ended (the server may still be working through the audio sent before the release)
    expect(page.locator("#transcript li")).to_have_attribute("data-ended", "true", timeout=20_000)
    heard = _heard(page)
    assert heard == SPOKEN.split()[:len(heard)]  # the start of the instruction, however far it got
    page.close()


def _press_and_release(page) -> None:
    page.locator("#talk").hover()
    page.mouse.down()
    page.mouse.up()


def test_a_refused_microphone_is_said_and_typing_goes_on(served, playwright):
    """A microphone the person does not allow (Chromium's fake device, but no fake consent: the
    prompt is refused), then the same page goes on with typing."""
    server, _ = served
    chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True,
                                          args=[*QUIET, "--use-fake-device-for-media-stream"])
    try:
        page = _open(chromium, server)
        _press_and_release(page)
        expect = playwright_api.expect
        expect(page.locator("#talk-status")).to_contain_text("the microphone is not allowed for this page")
        expect(page.locator("#talk")).to_have_attribute("aria-pressed", "false")
        page.locator("#words").press_sequentially("take ")
        expect(page.locator("#expected")).to_contain_text("a")
        expect(page.locator("#status")).not_to_have_text("rejected")
    finally:
        chromium.close()


def test_no_microphone_is_said(served, browser):
    server, _ = served
    page = _open(browser, server)  # this Chromium has no capture device at all
    _press_and_release(page)
    playwright_api.expect(page.locator("#talk-status")).to_contain_text("no microphone found")
    page.close()


def test_the_worklet_low_passes_before_it_decimates(served, browser):
    """The AudioWorklet alone, at 48 kHz in an OfflineAudioContext: a 1 kHz tone comes out at its level,
    a 12 kHz tone (which plain decimation would fold onto 4 kHz) does not come out at all."""
    server, _ = served
    page = browser.new_page()
    page.goto(f"http://127.0.0.1:{server.port}/")
    levels = page.evaluate("""async (frequencies) => {
      const levels = [];
      for (const frequency of frequencies) {
        const context = new OfflineAudioContext(1, 48000, 48000);
        await context.audioWorklet.addModule("/pcm-worklet.js");
        const node = new AudioWorkletNode(context, "pcm-16k", { processorOptions: { capturing: true } });
        const tone = new OscillatorNode(context, { frequency });
        const gain = new GainNode(context, { gain: 0.5 });
        tone.connect(gain).connect(node).connect(context.destination);
        const samples = [];
        const chunks = new Promise((resolve) => {  // 9 full chunks of 100 ms: the last 18 outputs
          node.port.onmessage = ({ data }) => {   // wait for input beyond the second's end
            samples.push(...new Int16Array(data.pcm));
            if (samples.length >= 14400) resolve();
          };
          setTimeout(resolve, 10000);  // a worklet that never answers fails the count below, not the run
        });
        tone.start();
        await context.startRendering();
        await chunks;
        const middle = samples.slice(2000, 14000);  // away from the filter's start
        levels.push(Math.sqrt(middle.reduce((sum, x) => sum + x * x, 0) / middle.length) / 32767);
        levels.push(samples.length);
      }
      return levels;
    }""", [1000, 12000])
    passed, passed_count, stopped, stopped_count = levels
    assert passed_count == stopped_count == 14400
    assert passed == pytest.approx(0.5 / 2 ** 0.5, rel=0.01)
    assert stopped < 0.5 / 2 ** 0.5 / 1000  # below -60 dB
    page.close()
