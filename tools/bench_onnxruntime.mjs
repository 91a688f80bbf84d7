#!/usr/bin/env node
// Time an ONNX export (tools/export_onnx.py) under ONNX Runtime's CPU execution provider
// (onnxruntime-node from the npm registry): the strongest CPU peer of `hdc-eval bench`.
//
//   node tools/bench_onnxruntime.mjs --model FILE.onnx [--prefix NPM_PREFIX] [--threads 2]
//       [--warmup 2] [--iters 10] [--ref pred.npy]
//
// Set-up once (the CPU binaries ship inside the npm package; the skip stops its install hook
// from fetching an optional CUDA part):
//   mkdir -p PREFIX && echo '{"private":true}' > PREFIX/package.json
//   ONNXRUNTIME_NODE_INSTALL=skip npm install --prefix PREFIX onnxruntime-node@1.31.1
// --prefix defaults to $HDC_ORT_PREFIX.
//
// Input: the synthetic RGB-D pattern of `hdc-eval bench` and tools/bench_torch.py at the
// model's input size (computed in float64, rounded to float32, as numpy does there).
// Session: intra-op threads = --threads, inter-op 1, sequential execution, graph optimisation
// "all". Prints one JSON object: runtime, version, median_s, min_s, cpu_s (per pass, user+sys
// of this process), times_s, load_s, peak_rss_mb (VmHWM, node included), node_baseline_rss_mb
// (VmRSS before onnxruntime is loaded), page_faults_per_pass, and with --ref max_abs_vs_ref.
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { performance } from 'node:perf_hooks';

function fail(msg) {
  process.stderr.write(`bench_onnxruntime: error: ${msg}\n`);
  process.exit(1);
}

function parseArgs(argv) {
  const a = { prefix: process.env.HDC_ORT_PREFIX || '', threads: 2, warmup: 2, iters: 10 };
  const ints = new Set(['--threads', '--warmup', '--iters']);
  for (let i = 0; i < argv.length; i++) {
    const k = argv[i];
    if (k === '-h' || k === '--help') {
      const text = readFileSync(new URL(import.meta.url), 'utf8').split('\n');
      process.stdout.write(text.filter((l) => l.startsWith('//')).map((l) => l.slice(3)).join('\n') + '\n');
      process.exit(0);
    }
    if (i + 1 >= argv.length) fail(`${k} needs a value`);
    const v = argv[++i];
    const key = k.replace(/^--/, '');
    if (!['model', 'prefix', 'threads', 'warmup', 'iters', 'ref'].includes(key)) fail(`unknown option ${k}`);
    if (ints.has(k)) {
      const n = Number(v);
      if (!Number.isInteger(n) || n < (k === '--warmup' ? 0 : 1)) fail(`${k} must be a whole number >= ${k === '--warmup' ? 0 : 1}, got '${v}'`);
      a[key] = n;
    } else {
      a[key] = v;
    }
  }
  if (!a.model) fail('--model FILE.onnx is required');
  if (!a.prefix) fail('--prefix NPM_PREFIX (or HDC_ORT_PREFIX) is required: where onnxruntime-node is installed');
  return a;
}

function readNpyFloat32(file) {
  let buf;
  try {
    buf = readFileSync(file);
  } catch (e) {
    fail(`cannot read '${file}': ${e.message}`);
  }
  if (buf.length < 10 || buf[0] !== 0x93 || buf.toString('latin1', 1, 6) !== 'NUMPY') fail(`'${file}' is not a .npy file`);
  const v1 = buf[6] === 1;
  const hlen = v1 ? buf.readUInt16LE(8) : buf.readUInt32LE(8);
  const start = (v1 ? 10 : 12) + hlen;
  const header = buf.toString('latin1', v1 ? 10 : 12, start);
  if (!/'descr':\s*'<f4'/.test(header) || /'fortran_order':\s*True/.test(header)) fail(`'${file}': expected little-endian float32 in C order`);
  return new Float32Array(buf.buffer.slice(buf.byteOffset + start, buf.byteOffset + buf.length));
}

// The bench pattern: rgb = 0.5 + 0.5 sin(0.05 x + 0.07 y + c); depth = 0.5 + 0.3 y/H + 0.1 cos(0.03 x),
// zero over [H/3, H/2) x [W/3, W/2).
function benchInput(h, w) {
  const rgb = new Float32Array(3 * h * w), depth = new Float32Array(h * w);
  for (let c = 0; c < 3; c++)
    for (let y = 0; y < h; y++)
      for (let x = 0; x < w; x++) rgb[(c * h + y) * w + x] = 0.5 + 0.5 * Math.sin(0.05 * x + 0.07 * y + c);
  const y0 = Math.floor(h / 3), y1 = Math.floor(h / 2), x0 = Math.floor(w / 3), x1 = Math.floor(w / 2);
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++)
      depth[y * w + x] = y >= y0 && y < y1 && x >= x0 && x < x1 ? 0 : 0.5 + 0.3 * y / h + 0.1 * Math.cos(0.03 * x);
  return { rgb, depth };
}

function statusKb(field) {
  const m = new RegExp(`^${field}:\\s+(\\d+) kB`, 'm').exec(readFileSync('/proc/self/status', 'utf8'));
  return m ? Number(m[1]) : NaN;
}

function minorFaults() {
  // /proc/self/stat field 10 is minflt; the command name (field 2) may hold spaces, so split after ')'.
  const s = readFileSync('/proc/self/stat', 'utf8');
  return Number(s.slice(s.lastIndexOf(')') + 2).split(' ')[7]);
}

const median = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2;
};

async function main() {
  const a = parseArgs(process.argv.slice(2));
  const baseline = statusKb('VmRSS') / 1024;
  const require = createRequire(path.join(path.resolve(a.prefix), 'package.json'));
  let ort;
  try {
    ort = require('onnxruntime-node');
  } catch (e) {
    fail(`onnxruntime-node not found under '${a.prefix}' (${e.code || e.message}); install it as the header says`);
  }
  const t0 = performance.now();
  let session;
  try {
    session = await ort.InferenceSession.create(a.model, {
      executionProviders: ['cpu'], intraOpNumThreads: a.threads, interOpNumThreads: 1,
      executionMode: 'sequential', graphOptimizationLevel: 'all',
    });
  } catch (e) {
    fail(`'${a.model}': ${e.message}`);
  }
  const loadS = (performance.now() - t0) / 1000;
  const dims = session.inputMetadata?.find?.((m) => m.name === 'depth')?.shape;
  let h = 240, w = 320;
  if (Array.isArray(dims) && dims.length === 3 && Number.isInteger(dims[1])) [h, w] = [dims[1], dims[2]];
  const { rgb, depth } = benchInput(h, w);
  const feeds = { rgb: new ort.Tensor('float32', rgb, [1, 3, h, w]), depth: new ort.Tensor('float32', depth, [1, h, w]) };
  let out;
  for (let i = 0; i < a.warmup; i++) out = (await session.run(feeds)).pred;
  const times = [], cpus = [];
  const f0 = minorFaults();
  for (let i = 0; i < a.iters; i++) {
    const c0 = process.cpuUsage();
    const s = performance.now();
    out = (await session.run(feeds)).pred;
    times.push((performance.now() - s) / 1000);
    const c = process.cpuUsage(c0);
    cpus.push((c.user + c.system) / 1e6);
  }
  const result = {
    runtime: 'onnxruntime-node', version: ort.env?.versions?.common ?? 'unknown', model: path.resolve(a.model),
    height: h, width: w, threads: a.threads, iters: a.iters, median_s: median(times), min_s: Math.min(...times),
    cpu_s: median(cpus), times_s: times, load_s: loadS, peak_rss_mb: statusKb('VmHWM') / 1024,
    node_baseline_rss_mb: baseline, page_faults_per_pass: (minorFaults() - f0) / a.iters,
  };
  if (a.ref) {
    const ref = readNpyFloat32(a.ref);
    if (ref.length !== out.data.length) fail(`'${a.ref}' holds ${ref.length} values, the output ${out.data.length}`);
    let m = 0;
    for (let i = 0; i < ref.length; i++) m = Math.max(m, Math.abs(ref[i] - out.data[i]));
    result.max_abs_vs_ref = m;
  }
  process.stdout.write(JSON.stringify(result) + '\n');
}

main().catch((e) => fail(e.stack || String(e)));
