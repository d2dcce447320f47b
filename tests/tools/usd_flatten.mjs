#!/usr/bin/env node
// usd_flatten.mjs STAGE.usda OUT.usda
//
// Opens STAGE with real OpenUSD (pxr 0.22, emscripten+pthreads build shipped in the
// npm package three-usdz-loader 1.0.9) and writes stage.ExportToString() -- the
// flattened stage, value clips resolved into time samples -- to OUT.usda.
// Every regular file in STAGE's folder is copied into the module's in-memory FS at
// its own absolute path first, so relative clip / manifest asset paths resolve.
//
// usd_flatten.mjs --strict STAGE.usda OUT.usda
//   as above, but OUT is still written and the exit status is 1 if OpenUSD printed any
//   warning or error (e.g. "Unable to open clip layer") other than the known, harmless
//   "Failed to find plugin for schema type 'UsdVol...'" coding errors of this build.
//
// Env: USD_LOADER_DIR, the npm package's folder (default build/node/node_modules/three-usdz-loader,
// where scripts/setup.sh installs it)
// Exit 0 on success; on failure a message on stderr and exit 1.
import { createRequire } from 'module';
import { fileURLToPath } from 'url';
import fs from 'fs';
import path from 'path';

const t0 = Date.now();
const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(import.meta.url);

function fail(msg) {
  process.stderr.write(`usd_flatten: ${msg}\n`);
  process.exit(1);
}
process.on('uncaughtException', (e) => fail(`uncaught: ${e && e.stack ? e.stack : e}`));
process.on('unhandledRejection', (e) => fail(`unhandled rejection: ${e && e.stack ? e.stack : e}`));

const argv = process.argv.slice(2);
const strict = argv[0] === '--strict';
if (strict) argv.shift();
const [stageArg, outArg] = argv;
if (!stageArg || !outArg || argv.length !== 2) fail('usage: node usd_flatten.mjs [--strict] STAGE.usda OUT.usda');
const stagePath = path.resolve(stageArg);
const outPath = path.resolve(outArg);
if (!fs.existsSync(stagePath)) fail(`stage not found: ${stagePath}`);

const pkgDir =
  process.env.USD_LOADER_DIR || path.join(here, '../../build/node/node_modules/three-usdz-loader');
const extDir = path.join(pkgDir, 'external');
for (const f of ['emHdBindings.js', 'emHdBindings.wasm', 'emHdBindings.data', 'emHdBindings.worker.js'])
  if (!fs.existsSync(path.join(extDir, f))) fail(`missing ${path.join(extDir, f)} (set USD_LOADER_DIR)`);
const shim = path.join(here, 'usd_worker_shim.cjs');
if (!fs.existsSync(shim)) fail(`missing ${shim}`);

// Environment the emscripten glue needs under Node:
//  - a global `location` (the .data package loader refuses to run without one),
//  - the pthread workers find the package dir through this env var (see usd_worker_shim.cjs).
process.env.USD_LOADER_EXTERNAL_DIR = extDir;
globalThis.location = { href: path.join(extDir, 'emHdBindings.js'), pathname: extDir + '/' };

const toAB = (b) => b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
const wasmBinary = fs.readFileSync(path.join(extDir, 'emHdBindings.wasm'));
const dataBytes = fs.readFileSync(path.join(extDir, 'emHdBindings.data'));

const usdMessages = [];
const printErr = (...a) => { const s = a.join(' '); usdMessages.push(s); process.stderr.write(`[usd] ${s}\n`); };

let M;
try {
  const getUsdModule = require(path.join(extDir, 'emHdBindings.js'));
  M = await getUsdModule(
    {
      wasmBinary,                                   // no fetch of the .wasm
      getPreloadedPackage: () => toAB(dataBytes),   // no XMLHttpRequest for the .data (plugInfo etc.)
      locateFile: (p) => (p.endsWith('.worker.js') ? shim : path.join(extDir, path.basename(p))),
      mainScriptUrlOrBlob: path.join(extDir, 'emHdBindings.js'),
      print: (...a) => process.stderr.write(`[usd:out] ${a.join(' ')}\n`),
      printErr,
    },
    extDir,
  );
} catch (e) {
  fail(`could not start the OpenUSD module: ${e && e.stack ? e.stack : e}`);
}
const tReady = Date.now();

// Copy the stage's folder into MEMFS at the same absolute paths.
const stageDir = path.dirname(stagePath);
let nFiles = 0, nBytes = 0;
try {
  M.FS.mkdirTree(stageDir);
  for (const name of fs.readdirSync(stageDir)) {
    const p = path.join(stageDir, name);
    const st = fs.statSync(p);
    if (!st.isFile()) continue;
    M.FS.writeFile(p, fs.readFileSync(p));
    nFiles++; nBytes += st.size;
  }
} catch (e) {
  fail(`copying ${stageDir} into the in-memory FS failed: ${e && e.stack ? e.stack : e}`);
}

let text;
try {
  const stage = M.UsdStage.Open(stagePath);
  if (!stage) fail(`UsdStage.Open(${stagePath}) returned nothing`);
  text = stage.ExportToString();
  if (typeof text !== 'string' || !text.startsWith('#usda')) fail(`ExportToString returned no usda text (${typeof text})`);
  if (stage.delete) try { stage.delete(); } catch {}
} catch (e) {
  const msg = typeof e === 'number' && M.getExceptionMessage ? M.getExceptionMessage(e) : e && e.stack ? e.stack : e;
  fail(`OpenUSD failed on ${stagePath}: ${msg}`);
}
try {
  fs.writeFileSync(outPath, text);
} catch (e) {
  fail(`writing ${outPath}: ${e}`);
}
process.stderr.write(
  `usd_flatten: ${stagePath} -> ${outPath} (${text.length} bytes); ` +
    `${nFiles} files / ${(nBytes / 1e6).toFixed(1)} MB loaded; module start ${tReady - t0} ms, total ${Date.now() - t0} ms` +
    (usdMessages.length ? `; ${usdMessages.length} USD message(s) above` : '') + '\n',
);
try { M.PThread && M.PThread.terminateAllThreads && M.PThread.terminateAllThreads(); } catch {}
// This build lacks the usdVol plugInfo, so every Volume/OpenVDBAsset prim yields a
// "Failed to find plugin for schema type 'UsdVol...'" coding error; flattening is unaffected.
const KNOWN = /Failed to find plugin for schema type 'UsdVol/;
const serious = usdMessages.filter((m) => m.trim() && !KNOWN.test(m));
if (strict && serious.length) fail(`--strict: ${serious.length} OpenUSD warning(s)/error(s) (OUT written anyway)`);
process.exit(0);
