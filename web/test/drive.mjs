// Drives Debian's chromium (headless, no sandbox) over the DevTools protocol to check the page of
// `demoseg serve` (tests/serve, docs/serve.md). It loads URL, records every change of the page's #status
// (state, step, progress, steps, errors) with the real time it was seen, collects the JavaScript exceptions,
// console errors and failed loads the browser reports, and takes a screenshot once the page shows what was
// asked for (or the time is up). Prints one JSON object; exits 0 if the browser ran, 2 if it could not.
//
//   node drive.mjs --url URL --out shot.png [--until-state finished] [--until-step final] [--timeout-ms 60000]
//                  [--width 1280 --height 800] [--chromium /usr/bin/chromium]
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import WebSocket from 'ws';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const url = args.url, out = args.out;
const untilState = args['until-state'] || null, untilStep = args['until-step'] || null;
const timeoutMs = Number(args['timeout-ms'] || 60000);
const width = Number(args.width || 1280), height = Number(args.height || 800);
if (!url || !out) {
  console.error('drive.mjs: --url and --out are required');
  process.exit(2);
}

const profile = mkdtempSync(join(tmpdir(), 'demoseg-chromium-'));
// WebGL without a GPU: SwiftShader, which chromium now wants opted into explicitly.
const chrome = spawn(args.chromium || 'chromium', [
  '--headless', '--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader', '--use-angle=swiftshader',
  '--no-first-run', '--no-default-browser-check', '--disable-extensions', '--remote-debugging-port=0',
  `--user-data-dir=${profile}`, `--window-size=${width},${height}`, 'about:blank',
], { stdio: ['ignore', 'ignore', 'pipe'] });

const result = { url, history: [], exceptions: [], console_errors: [], failed_loads: [], status: null, screenshot: null };
let finished = false;
function finish(code, why) {
  if (finished) return;
  finished = true;
  if (why) result.error = why;
  try { chrome.kill('SIGKILL'); } catch (e) { /* already gone */ }
  try { rmSync(profile, { recursive: true, force: true }); } catch (e) { /* best effort */ }
  process.stdout.write(JSON.stringify(result) + '\n');
  process.exit(code);
}
const hardStop = setTimeout(() => finish(2, `no result within ${timeoutMs + 20000} ms`), timeoutMs + 20000);
chrome.on('exit', (code) => finish(2, `chromium exited (code ${code}) before the check ended`));

let stderr = '';
const endpoint = await new Promise((resolve) => {
  chrome.stderr.on('data', (d) => {
    stderr += d.toString();
    const m = stderr.match(/DevTools listening on (ws:\/\/\S+)/);
    if (m) resolve(m[1]);
  });
  setTimeout(() => resolve(null), 20000);
});
if (!endpoint) finish(2, 'chromium did not open its DevTools port: ' + stderr.slice(-500));

const ws = new WebSocket(endpoint, { perMessageDeflate: false });
await new Promise((resolve, reject) => { ws.once('open', resolve); ws.once('error', reject); });
let nextId = 1;
const pending = new Map();
const listeners = [];
ws.on('message', (data) => {
  const msg = JSON.parse(data.toString());
  if (msg.id && pending.has(msg.id)) {
    const { resolve, reject } = pending.get(msg.id);
    pending.delete(msg.id);
    if (msg.error) reject(new Error(msg.error.message)); else resolve(msg.result);
  } else if (msg.method) {
    for (const l of listeners) l(msg);
  }
});
function send(method, params = {}, sessionId) {
  const id = nextId++;
  ws.send(JSON.stringify({ id, method, params, sessionId }));
  return new Promise((resolve, reject) => pending.set(id, { resolve, reject }));
}

const { targetId } = await send('Target.createTarget', { url: 'about:blank' });
const { sessionId } = await send('Target.attachToTarget', { targetId, flatten: true });
listeners.push((m) => {
  if (m.sessionId !== sessionId) return;
  if (m.method === 'Runtime.exceptionThrown') {
    const d = m.params.exceptionDetails;
    result.exceptions.push((d.exception && d.exception.description) || d.text);
  } else if (m.method === 'Runtime.consoleAPICalled' && (m.params.type === 'error' || m.params.type === 'assert')) {
    result.console_errors.push(m.params.args.map((a) => a.value ?? a.description ?? '').join(' '));
  } else if (m.method === 'Log.entryAdded' && m.params.entry.level === 'error') {
    // Failed resource loads (a 404 of three.js, of a step) arrive here, not as exceptions.
    result.failed_loads.push(`${m.params.entry.text} ${m.params.entry.url || ''}`.trim());
  }
});
await send('Runtime.enable', {}, sessionId);
await send('Log.enable', {}, sessionId);
await send('Page.enable', {}, sessionId);
await send('Emulation.setDeviceMetricsOverride', { width, height, deviceScaleFactor: 1, mobile: false }, sessionId);
const t0 = Date.now();
await send('Page.navigate', { url }, sessionId);

const probe = `(() => { const s = document.getElementById('status');
  if (!s) return null;
  return { ...s.dataset, progress_text: document.getElementById('progress').textContent,
           page_errors: window.demosegErrors || [] }; })()`;
let last = '';
while (Date.now() - t0 < timeoutMs) {
  let st = null;
  try {
    const r = await send('Runtime.evaluate', { expression: probe, returnByValue: true }, sessionId);
    st = r.result.value || null;
  } catch (e) { /* navigating */ }
  if (st) {
    const key = JSON.stringify([st.state, st.step, st.steps, st.progress, st.errors]);
    if (key !== last) {
      result.history.push({ t_ms: Date.now() - t0, state: st.state, step: st.step, steps: Number(st.steps || 0),
                            progress: st.progress });
      last = key;
    }
    result.status = st;
    const stateOk = !untilState || st.state === untilState;
    const stepOk = !untilStep || st.step === untilStep;
    if (stateOk && stepOk && st.step !== '') break;
  }
  await new Promise((r) => setTimeout(r, 100));
}
result.elapsed_ms = Date.now() - t0;
// Two frames after the last change, so the canvas holds what the page drew.
await send('Runtime.evaluate', {
  expression: 'new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(1))))', awaitPromise: true,
  returnByValue: true }, sessionId);
const shot = await send('Page.captureScreenshot', { format: 'png' }, sessionId);
writeFileSync(out, Buffer.from(shot.data, 'base64'));
result.screenshot = out;
clearTimeout(hardStop);
finish(0);
