// Runs the Khronos glTF validator on each file given and prints one line per file; exits 1 when
// any file has an error. Usage: node validate_gltf.mjs <web_client dir> FILE...
import { createRequire } from 'node:module';
import { readFileSync } from 'node:fs';
import { join, basename } from 'node:path';

const [webDir, ...files] = process.argv.slice(2);
const require = createRequire(join(webDir, 'package.json'));
const validator = require('gltf-validator');
let failed = 0;
for (const file of files) {
  const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), {
    uri: basename(file),
    externalResourceFunction: () => Promise.reject(new Error('no external resources')),
  });
  const { numErrors, numWarnings, messages } = report.issues;
  console.log(`${basename(file)}: ${numErrors} errors, ${numWarnings} warnings`);
  for (const m of messages.filter((m) => m.severity === 0)) {
    console.log(`  ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  }
  if (numErrors > 0) failed += 1;
}
process.exit(failed > 0 ? 1 : 0);
