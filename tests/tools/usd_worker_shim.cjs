// The pthread worker of tests/tools/usd_flatten.mjs, in place of emHdBindings.worker.js: gives the pthread worker
// a global `location` and the .data package bytes (so the package loader does not
// try XMLHttpRequest), then runs the original worker script unchanged otherwise.
'use strict';
const fs = require('fs');
const path = require('path');
const { workerData } = require('worker_threads');
const dir = (workerData && workerData.loaderExternalDir) || process.env.USD_LOADER_EXTERNAL_DIR;
globalThis.location = { href: path.join(dir, 'emHdBindings.js'), pathname: dir + '/' };
const dataBytes = fs.readFileSync(path.join(dir, 'emHdBindings.data'));
const dataBuf = dataBytes.buffer.slice(dataBytes.byteOffset, dataBytes.byteOffset + dataBytes.byteLength);
let src = fs.readFileSync(path.join(dir, 'emHdBindings.worker.js'), 'utf8');
const needle = 'var Module={};';
if (!src.includes(needle)) throw new Error('worker_shim: unexpected emHdBindings.worker.js layout');
src = src.replace(needle, 'var Module={getPreloadedPackage:function(){return __usdDataBuf;}};');
const fn = new Function('require', '__filename', '__dirname', '__usdDataBuf', src);
fn.call({}, require, path.join(dir, 'emHdBindings.worker.js'), dir, dataBuf);
