// Opens a `blobflow view` folder in headless Chromium through the DevTools protocol (Node's own
// WebSocket, no packages), waits for the model, steps to frames, saves screenshots and the
// canvas of each, and reports every request the page and its workers made.
//   node --experimental-websocket check_viewer.mjs CHROMIUM INDEX_HTML OUT_DIR [--play=S] FRAME...
// Writes OUT_DIR/viewer.FRAME.png (the page), OUT_DIR/canvas.FRAME.png (the WebGL picture) and
// prints a JSON report: {"frames": [{"frame", "label", "stateRows", "ms": to show it,
// "materials": [{"name", "type", "roughness", "transmission", "thickness", "ior"} a mesh]}],
// "requests": [url...],
// "loaded": [file name...], "readyMs": page load to the first frame shown, "played": frames
// shown in S seconds of play (with --play)}.
import { spawn } from 'node:child_process';
import { writeFileSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [chromiumPath, index, outDir, ...rest] = process.argv.slice(2);
const playArg = rest.find((a) => a.startsWith('--play='));
const playSeconds = playArg ? Number(playArg.slice(7)) : 0;
const frames = rest.filter((a) => a !== playArg).map(Number);
const profile = mkdtempSync(join(tmpdir(), 'blobflow-chromium-'));
// SwiftShader WebGL as root (shared/DESIGN.md); no background traffic of the browser's own.
const browser = spawn(chromiumPath, [
  '--headless', '--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
  '--disable-background-networking', '--disable-component-update', '--no-first-run',
  '--disable-sync', '--disable-default-apps', '--user-data-dir=' + profile,
  '--remote-debugging-port=0', 'about:blank'], { stdio: ['ignore', 'ignore', 'pipe'] });
let text = '';  // chromium's stderr, for messages
const fail = (message) => {
  console.error('check_viewer: ' + message + (text ? '\nchromium: ' + text.slice(-1500) : ''));
  browser.kill('SIGKILL');
  try { rmSync(profile, { recursive: true, force: true }); } catch { /* chromium still writing */ }
  process.exit(1);
};
let lastStep = 'start';
const step = (what) => { lastStep = what; };
setTimeout(() => fail('timed out at: ' + lastStep), 50000 + 1000 * playSeconds);  // also keeps node up while a reply is due

step('chromium starting');
const wsUrl = await new Promise((ok) => {
  browser.stderr.on('data', (d) => {
    text += d;
    const m = text.match(/DevTools listening on (ws:\/\/\S+)/);
    if (m) ok(m[1]);
  });
  browser.on('exit', (code) => fail('chromium exited (' + code + ')'));
});
const ws = new WebSocket(wsUrl);
await new Promise((ok) => {
  ws.onopen = ok;
  ws.onerror = () => fail('cannot connect to DevTools at ' + wsUrl);
});
ws.onclose = () => fail('the DevTools connection closed');
let nextId = 1;
const pending = new Map();
const requests = [];
const sessions = new Set();
ws.onmessage = (event) => {
  const msg = JSON.parse(event.data);
  if (msg.id && pending.has(msg.id)) {
    const { ok, ko } = pending.get(msg.id);
    pending.delete(msg.id);
    msg.error ? ko(new Error(JSON.stringify(msg.error))) : ok(msg.result);
  } else if (msg.method === 'Runtime.consoleAPICalled' || msg.method === 'Runtime.exceptionThrown') {
    // The page's console and uncaught errors, on stderr for whoever reads a failure.
    const p = msg.params;
    const text = p.exceptionDetails
      ? JSON.stringify(p.exceptionDetails.exception?.description ?? p.exceptionDetails.text)
      : p.args.map((a) => a.value ?? a.description).join(' ');
    console.error('page: ' + text);
  } else if (msg.method === 'Network.requestWillBeSent') {
    requests.push(msg.params.request.url);
  } else if (msg.method === 'Target.attachedToTarget') {
    // Workers (the Draco decoder's): their requests count too.
    const sid = msg.params.sessionId;
    sessions.add(sid);
    send('Network.enable', {}, sid).catch(() => {});
    send('Runtime.runIfWaitingForDebugger', {}, sid).catch(() => {});
  }
};
function send(method, params = {}, sessionId) {
  const id = nextId++;
  ws.send(JSON.stringify({ id, method, params, sessionId }));
  return new Promise((ok, ko) => pending.set(id, { ok, ko }));
}

step('DevTools connected');
const { targetId } = await send('Target.createTarget', { url: 'about:blank' });
const { sessionId: page } = await send('Target.attachToTarget', { targetId, flatten: true });
await send('Network.enable', {}, page);
await send('Page.enable', {}, page);
await send('Runtime.enable', {}, page);
await send('Target.setAutoAttach', { autoAttach: true, waitForDebuggerOnStart: true, flatten: true }, page);
await send('Emulation.setDeviceMetricsOverride',
           { width: 640, height: 480, deviceScaleFactor: 1, mobile: false }, page);
const evaluate = async (expression) => {
  const r = await send('Runtime.evaluate', { expression, awaitPromise: true, returnByValue: true }, page);
  if (r.exceptionDetails) fail('page: ' + JSON.stringify(r.exceptionDetails).slice(0, 500));
  return r.result.value;
};
step('navigating');
await send('Page.navigate', { url: pathToFileURL(resolve(index)).href }, page);
step('waiting for the model');
for (let i = 0; ; ++i) {
  const s = await evaluate('window.blobflowViewer ? JSON.stringify({ready: blobflowViewer.ready, ' +
                           'error: blobflowViewer.error}) : null');
  const state = s && JSON.parse(s);
  if (state && state.error) fail('the viewer failed: ' + state.error);
  if (state && state.ready) break;
  if (i > 250) fail('the model did not load in 25 s');
  await new Promise((ok) => setTimeout(ok, 100));
}
const report = { frames: [], requests: [] };
report.readyMs = await evaluate('blobflowViewer.readyMs');
if (playSeconds > 0) {
  step('playing');
  const before = await evaluate('blobflowViewer.shown');
  await evaluate("document.getElementById('play').click()");
  await new Promise((ok) => setTimeout(ok, 1000 * playSeconds));
  report.played = (await evaluate("document.getElementById('play').click(), blobflowViewer.shown")) -
                  before;
  report.playedSeconds = playSeconds;
}
for (const frame of frames) {
  // setFrame resolves once the frame is on the canvas (which keeps its drawing buffer): no
  // animation frame to wait for, which a busy headless browser may hold back.
  step('frame ' + frame);
  const info = await evaluate(`(async () => { const t0 = performance.now();
    await blobflowViewer.setFrame(${frame});
    const ms = performance.now() - t0;
    return JSON.stringify({ frame: blobflowViewer.frame, ms,
      label: document.getElementById('label').textContent,
      rows: document.getElementById('state').rows.length,
      materials: blobflowViewer.materials,
      canvas: document.getElementById('view').toDataURL('image/png') }); })()`);
  const r = JSON.parse(info);
  writeFileSync(join(outDir, `canvas.${frame}.png`), Buffer.from(r.canvas.split(',')[1], 'base64'));
  step('screenshot ' + frame);
  const shot = await send('Page.captureScreenshot', { format: 'png' }, page);
  writeFileSync(join(outDir, `viewer.${frame}.png`), Buffer.from(shot.data, 'base64'));
  report.frames.push({ frame: r.frame, label: r.label, stateRows: r.rows, ms: r.ms,
                       materials: r.materials });
}
report.requests = requests.filter((u) => !/^(file|data|blob):/.test(u));
report.loaded = requests.filter((u) => u.startsWith('file:')).map((u) => u.replace(/.*\//, ''));
step('closing');
browser.removeAllListeners('exit');  // its end is expected now
ws.onclose = null;
const exited = new Promise((ok) => browser.on('exit', ok));
send('Browser.close').catch(() => {});  // its reply may never come: the browser is gone
await Promise.race([exited, new Promise((ok) => setTimeout(ok, 5000))]);
browser.kill('SIGKILL');
try { rmSync(profile, { recursive: true, force: true }); } catch { /* a last write: left in tmp */ }
console.log(JSON.stringify(report));
process.exit(0);
