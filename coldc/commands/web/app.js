// The page of `coldc serve` (docs/serve.md): sends words, clicks and commands over the WebSocket and
// draws what the server answers (push-to-talk is in talk.js). Every text from the server goes through textContent or an SVG
// attribute, never through innerHTML, so nothing a user typed can become markup.
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);
const socket = new WebSocket(`ws://${location.host}/ws`);
let plan = null;
let update = null;
let downloads = [];

function send(message) {
  if (socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(message));
}

socket.addEventListener("open", () => {
  $("connection").textContent = "connected";
  $("connection").dataset.state = "open";
});
socket.addEventListener("close", () => {
  $("connection").textContent = "disconnected";
  $("connection").dataset.state = "closed";
});
socket.addEventListener("message", (event) => {
  const message = JSON.parse(event.data);
  if (message.type === "view") showView(message);
  else if (message.type === "update") { update = message; showUpdate(message); drawOverlay(); }
  else if (message.type === "plan") { plan = message.plan; showPlan(); drawOverlay(); }
  else if (message.type === "pointed") showPointed(message);
  else if (message.type === "heard") transcribe(message.text, "heard", message.confidence);
  else if (message.type === "listening") showListening(message);
  else if (message.type === "speech") showSpeech(message);
  else if (message.type === "error") $("error").textContent = message.message;
});

function showView(view) {
  const picture = $("picture");
  picture.src = view.image;
  picture.width = view.width;
  picture.height = view.height;
  const overlay = $("overlay");
  overlay.setAttribute("width", view.width);
  overlay.setAttribute("height", view.height);
  overlay.setAttribute("viewBox", `0 0 ${view.width} ${view.height}`);
  const cameras = $("cameras");
  cameras.replaceChildren(...view.cameras.map((name) => {
    const button = document.createElement("button");
    button.type = "button";
    button.textContent = `${name} camera`;
    button.dataset.camera = name;
    button.setAttribute("aria-pressed", String(name === view.camera));
    button.addEventListener("click", () => send({ type: "camera", name }));
    return button;
  }));
}

function showUpdate(u) {
  $("error").textContent = "";
  $("status").textContent = u.status + (u.accepted ? " (accepted)" : "");
  const hints = [...u.expected.hints];  // most useful first
  if (u.expected.end) hints.push("(end)");
  $("expected").textContent = hints.join("  ") || "nothing";
  $("meaning").textContent = u.meaning;
  $("question").textContent = u.question
    ? u.question.text + (u.question.options.length ? ` (${u.question.options.join(" or ")})` : "") : "";
  $("feedback").textContent = [...u.feedback, ...u.notes].join("\n");
  $("message").textContent = [u.message || "", ...u.ignored.map((s) => `not understood: '${s}'`)]
    .filter((line) => line).join("\n");
}

// The transcript: one line an utterance, each word marked as typed or heard (with the recogniser's
// confidence); it is cleared by Reset.
function transcribe(text, how, confidence) {
  const transcript = $("transcript");
  let line = transcript.lastElementChild;
  if (line === null || line.dataset.ended === "true") {
    line = document.createElement("li");
    transcript.append(line);
  }
  const word = document.createElement("span");
  word.className = how;
  word.textContent = text;
  if (confidence !== undefined && confidence !== null) {
    word.dataset.confidence = confidence;
    word.title = `heard with confidence ${confidence.toFixed(2)}`;
  }
  line.append(word, " ");
}

function endTranscriptLine() {
  const line = $("transcript").lastElementChild;
  if (line !== null) line.dataset.ended = "true";
}

function sendWord(text) {
  send({ type: "word", text });
  transcribe(text, "typed");
}

function sendEnd() {
  send({ type: "end" });
  endTranscriptLine();
}

function showPointed(p) {
  $("pointed").textContent = p.target
    ? `pointed at ${p.target.kind} ${p.target.name}` + (p.message ? `: ${p.message}` : "")
    : p.message;
}

function showPlan() {
  const panel = $("plan-panel");
  downloads.forEach((url) => URL.revokeObjectURL(url));
  downloads = [];
  panel.hidden = plan === null;
  if (plan === null) return;
  $("makespan").textContent = `makespan ${plan.makespan.toFixed(1)} s`;
  $("gantt").src = plan.gantt;
  link($("rapid-link"), plan.rapid.text, plan.rapid.name, "text/plain");
  link($("verification-link"), plan.verification.text, "verification.json", "application/json");
  $("verdict").textContent = plan.verification.ok ? "verified: PASS" : "verified: FAIL";
}

function link(anchor, text, name, type) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  downloads.push(url);
  anchor.href = url;
  anchor.download = name;
}

function svg(tag, attributes) {
  const node = document.createElementNS(SVG, tag);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  return node;
}

function drawOverlay() {
  const overlay = $("overlay");
  const nodes = [];
  for (const h of (update ? update.highlights : [])) {
    const polygon = svg("polygon", { points: h.polygon.map((p) => p.join(",")).join(" "), class: h.role });
    polygon.dataset.name = h.name;
    nodes.push(polygon);
  }
  if (plan) {
    const points = plan.path.filter((p) => p !== null);
    nodes.push(svg("polyline", { points: points.map((p) => p.join(",")).join(" "), class: "path" }));
    for (const mark of plan.marks) {
      if (mark.at === null) continue;
      const circle = svg("circle", { cx: mark.at[0], cy: mark.at[1], r: 5, class: mark.op });
      circle.dataset.location = mark.location;
      nodes.push(circle);
    }
  }
  overlay.replaceChildren(...nodes);
}

$("picture").addEventListener("click", (event) => {
  const picture = event.currentTarget;
  const x = Math.floor(event.offsetX * picture.naturalWidth / picture.clientWidth);
  const y = Math.floor(event.offsetY * picture.naturalHeight / picture.clientHeight);
  send({ type: "click", x, y });
});

// Each space sends the word before it, so the feedback follows the typing; Enter sends the last
// word and ends the utterance.
const words = $("words");
words.addEventListener("input", () => {
  const parts = words.value.split(/\s+/);
  if (parts.length < 2) return;
  const rest = parts.pop();
  for (const word of parts) if (word) sendWord(word);
  words.value = rest;
});
words.addEventListener("keydown", (event) => {
  if (event.key !== "Enter") return;
  const word = words.value.trim();
  if (word) sendWord(word);
  words.value = "";
  sendEnd();
});
$("end").addEventListener("click", sendEnd);
$("undo").addEventListener("click", () => send({ type: "undo" }));
$("reset").addEventListener("click", () => {
  send({ type: "reset" });
  $("transcript").replaceChildren();
});
