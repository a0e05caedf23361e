// Push-to-talk of `coldc serve` (docs/serve.md §Speech): while the button (or the space bar, when
// the text box does not have the focus) is held, the microphone's audio goes to the server as binary
// WebSocket frames of 16 kHz mono 16-bit little-endian PCM, converted by the AudioWorklet in
// /pcm-worklet.js. The server recognises the words and feeds them to the same dialog session as
// typed words. The microphone is opened at the first press (never before), then kept open.
"use strict";

const talk = {
  button: $("talk"),
  available: false,
  held: false,  // the person is holding the button or the space bar
  streaming: false,  // audio of an utterance is being sent
  stopping: false,  // the worklet was told to stop; its last chunk ends the utterance
  again: false,  // pressed again while stopping: a new utterance starts once the last one is closed
  node: null,  // the AudioWorkletNode, once the microphone is open
  opening: null,  // the promise of opening it
};

function showTalk(text) {
  $("talk-status").textContent = text;
}

// Why the microphone cannot be used, said so that the person knows what to do.
function microphoneProblem(error) {
  if (error.name === "NotAllowedError" || error.name === "SecurityError")
    return "the microphone is not allowed for this page: allow it in the browser's site settings and press again; "
      + "typing and pointing still work";
  if (error.name === "NotFoundError" || error.name === "OverconstrainedError")
    return "no microphone found: connect one and press again; typing and pointing still work";
  if (error.name === "NotReadableError")
    return "the microphone is busy or failed (another program may hold it); typing and pointing still work";
  return `the microphone cannot be used (${error.message}); typing and pointing still work`;
}

async function openMicrophone() {
  if (!window.isSecureContext || !navigator.mediaDevices || !window.AudioWorkletNode) {
    const problem = new Error("the browser offers the microphone only to secure pages: open the page as "
      + "http://localhost:PORT or http://127.0.0.1:PORT on the server's machine, or over https");
    problem.name = "Insecure";
    throw problem;
  }
  const stream = await navigator.mediaDevices.getUserMedia({
    audio: { channelCount: 1, echoCancellation: false, noiseSuppression: false, autoGainControl: false },
  });
  const context = new AudioContext();
  await context.audioWorklet.addModule("/pcm-worklet.js");
  const node = new AudioWorkletNode(context, "pcm-16k");
  context.createMediaStreamSource(stream).connect(node);
  node.connect(context.destination);  // its output is silence; connected, it is always processed
  node.port.onmessage = (event) => chunk(event.data);
  await context.resume();
  talk.node = node;
}

function chunk({ pcm, last }) {
  if (!talk.streaming && !talk.stopping) return;
  if (pcm.byteLength > 0) socket.send(pcm);
  if (last && talk.stopping) {
    talk.stopping = false;
    send({ type: "release" });
    if (talk.again) startUtterance();
  }
}

async function press() {
  if (talk.held || !talk.available) return;
  talk.held = true;
  talk.button.setAttribute("aria-pressed", "true");
  if (talk.node === null) {
    showTalk("opening the microphone…");
    talk.opening = talk.opening || openMicrophone();
    try {
      await talk.opening;
    } catch (error) {
      talk.opening = null;
      showTalk(error.name === "Insecure" ? error.message : microphoneProblem(error));
      talk.held = false;
      talk.button.setAttribute("aria-pressed", "false");
      return;
    }
  }
  if (talk.stopping) talk.again = true;  // pressed again before the last utterance was closed
  else startUtterance();
}

// The utterance's audio clock starts when the server reads "talk": the worklet's first sample follows it.
function startUtterance() {
  talk.again = false;
  if (!talk.held || socket.readyState !== WebSocket.OPEN) {  // released while the microphone opened
    showTalk("the microphone is ready: hold to talk");
    return;
  }
  talk.node.port.postMessage("start");
  send({ type: "talk" });
  talk.streaming = true;
  showTalk("listening… release to end the utterance");
}

function stopStreaming() {
  if (!talk.streaming) return;
  talk.streaming = false;
  talk.stopping = true;
  talk.node.port.postMessage("stop");
}

function release() {
  if (!talk.held) return;
  talk.held = false;
  talk.again = false;
  talk.button.setAttribute("aria-pressed", "false");
  if (talk.streaming) showTalk("");
  stopStreaming();
}

// The server's word on the utterance: whether speech is possible at all, and when it ended one.
function showSpeech(message) {
  if (!message.available) release();
  talk.available = message.available;
  talk.button.disabled = !message.available;
  showTalk(message.available ? "" : message.message);
}

function showListening(message) {
  if (message.active) {
    if (message.message) showTalk(message.message);
    return;
  }
  stopStreaming();
  endTranscriptLine();
  if (message.reason !== "released") showTalk(message.message);
}

talk.button.addEventListener("pointerdown", (event) => {
  if (event.button !== 0) return;
  talk.button.setPointerCapture(event.pointerId);
  press();
});
for (const type of ["pointerup", "pointercancel"]) talk.button.addEventListener(type, release);
talk.button.addEventListener("keydown", (event) => {  // Enter toggles, for those who cannot hold a key
  if (event.key !== "Enter" || event.repeat) return;
  event.preventDefault();
  if (talk.held) release(); else press();
});

function typing(target) {
  return target instanceof HTMLInputElement || target instanceof HTMLTextAreaElement || target.isContentEditable;
}
document.addEventListener("keydown", (event) => {
  if (event.key !== " " || typing(event.target) || !talk.available) return;
  event.preventDefault();  // no scrolling, no button activation
  if (!event.repeat) press();
});
document.addEventListener("keyup", (event) => {
  if (event.key !== " " || typing(event.target) || !talk.available) return;
  event.preventDefault();
  release();
});
window.addEventListener("blur", release);
socket.addEventListener("close", () => showSpeech({ available: false, message: "disconnected: reload the page" }));  // a key released in another window never comes back here
