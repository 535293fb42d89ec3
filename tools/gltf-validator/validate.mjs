// Runs the Khronos glTF-Validator (npm gltf-validator, version pinned in
// package-lock.json) on .glb/.gltf files and prints, per file, the numbers of
// errors, warnings, infos and hints with every message.
//
//   node tools/gltf-validator/validate.mjs FILE.glb [FILE.glb ...]
//
// Exit status: 0 when no file has an error (warnings are printed, not fatal),
// 1 when any file has an error, 2 when a file cannot be read or the
// validator rejects it outright, 77 when the validator package is not
// installed (`npm ci` in this folder; scripts/install-deps.sh does it), so
// ctest reports the test as skipped instead of passed.
import { readFile } from 'node:fs/promises';
import path from 'node:path';

const kSkip = 77;
const kSeverity = ['error', 'warning', 'info', 'hint'];

const files = process.argv.slice(2);
if (files.length === 0 || files.includes('--help')) {
  console.error('usage: node validate.mjs FILE.glb [FILE.glb ...]');
  process.exit(files.length === 0 ? 2 : 0);
}

let validator;
try {
  validator = await import('gltf-validator');
} catch (e) {
  console.error(`validate.mjs: gltf-validator is not installed (run "npm ci" in ${path.dirname(new URL(import.meta.url).pathname)}): ${e.message}`);
  process.exit(kSkip);
}

let status = 0;
for (const file of files) {
  let bytes;
  try {
    bytes = new Uint8Array(await readFile(file));
  } catch (e) {
    console.error(`${file}: cannot read: ${e.message}`);
    status = Math.max(status, 2);
    continue;
  }
  let report;
  try {
    report = await validator.validateBytes(bytes, {
      uri: path.basename(file),
      maxIssues: 0,  // every message, not the first 100
      writeTimestamp: false,
    });
  } catch (e) {
    console.error(`${file}: the validator rejected the file: ${e}`);
    status = Math.max(status, 2);
    continue;
  }
  const issues = report.issues;
  console.log(`${file}: glTF-Validator ${report.validatorVersion}: ${issues.numErrors} errors, ` +
              `${issues.numWarnings} warnings, ${issues.numInfos} infos, ${issues.numHints} hints`);
  for (const m of issues.messages) {
    console.log(`  ${kSeverity[m.severity] ?? m.severity} ${m.code}: ${m.message}${m.pointer ? ` (${m.pointer})` : ''}`);
  }
  if (issues.truncated) console.log('  (message list truncated by the validator)');
  if (issues.numErrors > 0) status = Math.max(status, 1);
}
process.exit(status);
