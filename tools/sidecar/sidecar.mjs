#!/usr/bin/env node
// semfuse's ONNX sidecar: runs ONNX models with ONNX Runtime (npm
// onnxruntime-node, CPU execution provider) for the semfuse host, which
// starts this process and talks to it over stdin/stdout with the framed
// protocol of docs/sidecar.md. It knows nothing of images or classes: the
// host sends named tensors and gets named tensors back; the model contract
// (what the tensors mean) is the host's business.
//
//   node tools/sidecar/sidecar.mjs [--threads N]
//
// Diagnostics go to stderr (the host keeps its tail for error messages).
import { readMessage, writeMessage, Type } from './protocol.mjs';

const IN = 0;
const OUT = 1;

let ort;
try {
  ort = (await import('onnxruntime-node')).default;
} catch (e) {
  process.stderr.write(`semfuse sidecar: cannot load onnxruntime-node (${e.message}); ` +
                       'run scripts/install-deps.sh (npm ci in tools/sidecar)\n');
  process.exit(3);
}

// Element type name -> typed array constructor, as onnxruntime-node's Tensor takes them.
const ARRAYS = {
  float32: Float32Array,
  float64: Float64Array,
  float16: Uint16Array,
  int64: BigInt64Array,
  int32: Int32Array,
  int8: Int8Array,
  uint8: Uint8Array,
  bool: Uint8Array,
};

function option(name, fallback) {
  const at = process.argv.indexOf(name);
  return at >= 0 && at + 1 < process.argv.length ? process.argv[at + 1] : fallback;
}
const threads = Number(option('--threads', '0'));

let session = null;
let modelPath = null;

function elementCount(dims) {
  return dims.reduce((n, d) => n * d, 1);
}

// One input tensor described by `d` ({name, type, dims, offset, bytes}), a
// view of the request's data without a copy.
function inputTensor(d, data) {
  const Array = ARRAYS[d.type];
  if (!Array) throw new Error(`input '${d.name}': unsupported element type '${d.type}'`);
  if (!Number.isInteger(d.offset) || d.offset % 8 !== 0) throw new Error(`input '${d.name}': offset not 8-aligned`);
  const count = elementCount(d.dims);
  if (count * Array.BYTES_PER_ELEMENT !== d.bytes) {
    throw new Error(`input '${d.name}': ${d.bytes} bytes for dims [${d.dims}] of ${d.type}`);
  }
  if (d.offset + d.bytes > data.length) throw new Error(`input '${d.name}': past the end of the data`);
  const view = new Array(data.buffer, data.byteOffset + d.offset, count);
  return new ort.Tensor(d.type, view, d.dims);
}

async function load(json) {
  if (typeof json.model !== 'string') throw new Error('load: no model path');
  const t0 = performance.now();
  const options = { executionProviders: ['cpu'], graphOptimizationLevel: 'all' };
  if (threads > 0) {
    options.intraOpNumThreads = threads;
    options.interOpNumThreads = 1;
  }
  session = null;
  session = await ort.InferenceSession.create(json.model, options);
  modelPath = json.model;
  return { model: modelPath, inputs: session.inputNames, outputs: session.outputNames,
           load_ms: performance.now() - t0 };
}

async function infer(json, data) {
  if (!session) throw new Error('infer before a model was loaded');
  if (!Array.isArray(json.inputs)) throw new Error('infer: no inputs');
  const feeds = {};
  for (const d of json.inputs) feeds[d.name] = inputTensor(d, data);
  const t0 = performance.now();
  const results = await session.run(feeds);
  const inferenceMs = performance.now() - t0;
  const outputs = [];
  const chunks = [];
  let offset = 0;
  for (const name of session.outputNames) {
    const t = results[name];
    const bytes = t.data.byteLength;
    outputs.push({ name, type: t.type, dims: t.dims.map(Number), offset, bytes });
    chunks.push(t.data);
    offset += bytes;
    const pad = (8 - (offset % 8)) % 8;  // keep every tensor 8-aligned for the host
    if (pad) {
      chunks.push(Buffer.alloc(pad));
      offset += pad;
    }
  }
  return { json: { outputs, inference_ms: inferenceMs }, chunks };
}

writeMessage(OUT, Type.HELLO, 0, { sidecar: 'semfuse-onnx-sidecar', protocol: 1,
                                   onnxruntime: ort.env.versions?.common ?? 'unknown', node: process.version });

for (;;) {
  let message;
  try {
    message = readMessage(IN);
  } catch (e) {
    // The stream is out of step: say why and stop, the host cannot go on.
    try { writeMessage(OUT, Type.ERROR, 0, { message: `protocol: ${e.message}`, fatal: true }); } catch {}
    process.stderr.write(`semfuse sidecar: protocol: ${e.message}\n`);
    process.exit(2);
  }
  if (message === null) process.exit(0);  // the host closed our input: done
  const { type, sequence, json, data } = message;
  try {
    if (type === Type.LOAD) {
      writeMessage(OUT, Type.LOADED, sequence, await load(json));
    } else if (type === Type.INFER) {
      const r = await infer(json, data);
      writeMessage(OUT, Type.RESULT, sequence, r.json, r.chunks);
    } else if (type === Type.SHUTDOWN) {
      writeMessage(OUT, Type.BYE, sequence, {});
      process.exit(0);
    } else {
      throw new Error(`unknown message type ${type}`);
    }
  } catch (e) {
    const text = String(e && e.message ? e.message : e).split('\n').slice(0, 4).join(' ');
    writeMessage(OUT, Type.ERROR, sequence, { message: text, request: type, model: modelPath });
  }
}
