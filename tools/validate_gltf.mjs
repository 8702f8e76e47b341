#!/usr/bin/env node
// Validate a .glb or .gltf file with the Khronos glTF validator (npm gltf-validator, pinned in
// package.json; install with `npm ci --prefix tools`).
//
// usage: node tools/validate_gltf.mjs FILE [--max-issues N]
//
// Prints the validator's JSON report on stdout and one summary line on stderr
// ("FILE: N errors, N warnings, N infos, N hints"). Exit code: 0 when the report has
// no errors, 1 when it has errors, 2 on bad usage or when the file cannot be read or parsed.
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

function usage(message) {
  if (message) console.error(message);
  console.error("usage: node tools/validate_gltf.mjs FILE [--max-issues N]");
  process.exit(2);
}

const args = process.argv.slice(2);
let file = null;
let maxIssues = 1000;
for (let i = 0; i < args.length; i++) {
  if (args[i] === "--max-issues") {
    maxIssues = Number.parseInt(args[++i], 10);
    if (!Number.isFinite(maxIssues) || maxIssues < 0) usage("--max-issues needs a number >= 0");
  } else if (file === null) {
    file = args[i];
  } else {
    usage(`unexpected argument ${args[i]}`);
  }
}
if (file === null) usage();

let bytes;
try {
  bytes = new Uint8Array(await readFile(file));
} catch (err) {
  console.error(`${file}: cannot read: ${err.message}`);
  process.exit(2);
}

const dir = path.dirname(path.resolve(file));
let report;
try {
  report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues,
    // external buffers and images of a .gltf, relative to its folder
    externalResourceFunction: (uri) => readFile(path.resolve(dir, decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
  });
} catch (err) {
  console.error(`${file}: validator failed: ${err}`);
  process.exit(2);
}

process.stdout.write(JSON.stringify(report, null, 2) + "\n");
const { numErrors, numWarnings, numInfos, numHints } = report.issues;
console.error(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints`);
process.exit(numErrors === 0 ? 0 : 1);
