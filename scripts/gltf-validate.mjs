#!/usr/bin/env node
// Validates a glTF 2.0 file (.glb or .gltf) with the Khronos glTF validator (the npm package
// `gltf-validator`, installed by `npm ci --prefix scripts`) and prints its report as JSON on
// standard output: {"file", "numErrors", "numWarnings", "numInfos", "numHints", "truncated",
// "messages": [{"code", "severity", "message", "pointer"}], "info"}; severity 0 error, 1 warning,
// 2 information, 3 hint.
//
// Usage: node scripts/gltf-validate.mjs FILE
// Exit code: 0 when the report was printed (whatever it says), 2 on bad usage or when the file
// cannot be read or the validator cannot run. External resources (buffers or images named by a
// relative URI in a .gltf) are read from the file's folder only; nothing is fetched from the
// network.

import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

const file = process.argv[2];
if (!file || process.argv.length > 3) {
  console.error("usage: node scripts/gltf-validate.mjs FILE.glb|FILE.gltf");
  process.exit(2);
}

try {
  const bytes = new Uint8Array(await readFile(file));
  const folder = path.dirname(path.resolve(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: async (uri) => {
      if (/^[a-z][a-z0-9+.-]*:/i.test(uri)) {
        throw new Error(`refusing to fetch ${uri}: only relative file URIs are read`);
      }
      return new Uint8Array(await readFile(path.resolve(folder, decodeURIComponent(uri))));
    },
  });
  const issues = report.issues;
  const out = {
    file,
    numErrors: issues.numErrors,
    numWarnings: issues.numWarnings,
    numInfos: issues.numInfos,
    numHints: issues.numHints,
    truncated: issues.truncated,
    messages: issues.messages,
    info: report.info,
  };
  console.log(JSON.stringify(out, null, 2));
} catch (e) {
  console.error(`gltf-validate: ${file}: ${e instanceof Error ? e.message : e}`);
  process.exit(2);
}
