// Runs the Khronos glTF-Validator (npm package gltf-validator) on one .glb and prints its issue
// counts and messages, the extensions used and the material count, as one JSON line. Exit code 3 if the file cannot be validated at all.
'use strict';
const fs = require('fs');
const validator = require('gltf-validator');

const file = process.argv[2];
validator
  .validateBytes(new Uint8Array(fs.readFileSync(file)), {maxIssues: 200})
  .then((report) => {
    const issues = report.issues;
    console.log(JSON.stringify({
      errors: issues.numErrors,
      warnings: issues.numWarnings,
      infos: issues.numInfos,
      messages: issues.messages.map((m) => `${m.severity} ${m.code} ${m.pointer || ''} ${m.message}`),
      extensionsUsed: (report.info && report.info.extensionsUsed) || [],
      materialCount: report.info ? report.info.materialCount : 0,
    }));
  })
  .catch((error) => {
    console.error(`validate_gltf: ${file}: ${error}`);
    process.exit(3);
  });
