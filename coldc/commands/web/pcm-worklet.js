// The AudioWorklet of `coldc serve`'s push-to-talk (docs/serve.md §Speech): the microphone at the
// audio context's rate in, 16 kHz mono 16-bit PCM out, in chunks of 100 ms posted to the page.
//
// Resampling is band-limited: every output sample is the input convolved with a Blackman-windowed
// sinc low-pass evaluated at the output sample's position in the input: cut-off 0.45 of the lower
// of the two rates (7.2 kHz for 16 kHz out), 16 zero crossings each side. At 48 kHz that is flat
// within 0.5 dB to 6.5 kHz, -6 dB at 7.2 kHz, -33 dB at 8 kHz and below -70 dB from 8.4 kHz on, so
// what lies above 8 kHz is gone before it could fold back into the speech band. Any ratio works: at 48 kHz the outputs fall on
// every third input sample; at 44.1 kHz on fractional positions, the kernel tabulated at 1/512 of an
// input sample.
"use strict";

const OUTPUT_RATE = 16000;
const CHUNK_SAMPLES = 1600;
const ZERO_CROSSINGS = 16;
const PHASES = 512;

function blackman(u) {  // u in [-1, 1]
  return 0.42 + 0.5 * Math.cos(Math.PI * u) + 0.08 * Math.cos(2 * Math.PI * u);
}

// kernel[phase * taps + k]: the weight of input sample floor(t) - half + 1 + k for an output at t
// whose fractional part is phase / PHASES; each phase's weights sum to 1 (unit gain at DC).
function lowPassKernel(cutoff, half) {
  const taps = 2 * half;
  const kernel = new Float32Array((PHASES + 1) * taps);
  for (let phase = 0; phase <= PHASES; phase++) {
    let sum = 0;
    for (let k = 0; k < taps; k++) {
      const distance = k - half + 1 - phase / PHASES;  // input sample minus output position
      const x = 2 * cutoff * distance;
      const sinc = x === 0 ? 1 : Math.sin(Math.PI * x) / (Math.PI * x);
      const weight = Math.abs(distance) >= half ? 0 : 2 * cutoff * sinc * blackman(distance / half);
      kernel[phase * taps + k] = weight;
      sum += weight;
    }
    for (let k = 0; k < taps; k++) kernel[phase * taps + k] /= sum;
  }
  return kernel;
}

// processorOptions.capturing: capture from the first sample on, without waiting for "start" (for an
// OfflineAudioContext, which may render everything before a message reaches the worklet).
class Pcm16kProcessor extends AudioWorkletProcessor {
  constructor(options) {
    super();
    this.step = sampleRate / OUTPUT_RATE;  // input samples per output sample
    const cutoff = 0.45 * Math.min(sampleRate, OUTPUT_RATE) / sampleRate;  // cycles per input sample
    this.half = Math.ceil(ZERO_CROSSINGS / (2 * cutoff));
    this.taps = 2 * this.half;
    this.kernel = lowPassKernel(cutoff, this.half);
    this.input = new Float32Array(4 * this.taps + 4096);  // recent input; input[0] is sample `base`
    this.base = -this.half;  // the filter starts on silence
    this.length = this.half;
    this.position = 0;  // the next output's position, in input samples
    this.chunk = new DataView(new ArrayBuffer(2 * CHUNK_SAMPLES));
    this.filled = 0;
    this.capturing = Boolean(options.processorOptions && options.processorOptions.capturing);
    this.port.onmessage = (event) => this.command(event.data);
  }

  // "start": a new utterance begins with the next output sample; "stop": post what is left of it.
  command(what) {
    if (what === "start") {
      this.capturing = true;
      this.filled = 0;
    } else if (what === "stop") {
      this.capturing = Boolean(options.processorOptions && options.processorOptions.capturing);
      const rest = this.chunk.buffer.slice(0, 2 * this.filled);
      this.filled = 0;
      this.port.postMessage({ pcm: rest, last: true }, [rest]);
    }
  }

  process(inputs) {
    const channels = inputs[0];
    if (channels && channels.length > 0) this.take(channels);
    return true;
  }

  take(channels) {
    const frames = channels[0].length;
    if (this.length + frames > this.input.length) this.grow(frames);
    for (let i = 0; i < frames; i++) {
      let sum = 0;
      for (const channel of channels) sum += channel[i];
      this.input[this.length + i] = sum / channels.length;  // mixed down to mono
    }
    this.length += frames;
    this.resample();
  }

  grow(frames) {
    const bigger = new Float32Array(2 * (this.length + frames));
    bigger.set(this.input.subarray(0, this.length));
    this.input = bigger;
  }

  resample() {
    const { half, taps, kernel, input } = this;
    while (Math.floor(this.position) + half < this.base + this.length) {
      const whole = Math.floor(this.position);
      const phase = Math.round((this.position - whole) * PHASES);
      const first = whole - half + 1 - this.base;
      let value = 0;
      for (let k = 0; k < taps; k++) value += kernel[phase * taps + k] * input[first + k];
      if (this.capturing) this.emit(value);
      this.position += this.step;
    }
    const keep = Math.floor(this.position) - half + 1 - this.base;  // the oldest sample still needed
    if (keep > 0) {
      input.copyWithin(0, keep, this.length);
      this.length -= keep;
      this.base += keep;
    }
  }

  emit(value) {
    const clipped = Math.max(-1, Math.min(1, value));
    this.chunk.setInt16(2 * this.filled++, Math.round(clipped * 32767), true);  // little-endian
    if (this.filled === CHUNK_SAMPLES) {
      const full = this.chunk.buffer;
      this.chunk = new DataView(new ArrayBuffer(2 * CHUNK_SAMPLES));
      this.filled = 0;
      this.port.postMessage({ pcm: full, last: false }, [full]);
    }
  }
}

registerProcessor("pcm-16k", Pcm16kProcessor);
