// Validates glTF files with the Khronos glTF-Validator (npm "gltf-validator",
// a library: it has no command line). Prints one JSON line per file with the
// counts and the messages; exits 1 if any file has an error or a warning.
//   node tests/gltf_validate.js FILE...     (LUMITEX_NPM_TOOLS: the npm prefix)
'use strict';
const fs = require('fs');
const path = require('path');
const prefix = process.env.LUMITEX_NPM_TOOLS || path.join(__dirname, '..', '.npm-tools');
const validator = require(path.join(prefix, 'node_modules', 'gltf-validator'));

async function main() {
  let bad = 0;
  for (const file of process.argv.slice(2)) {
    const dir = path.dirname(file);
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      maxIssues: 100,
      externalResourceFunction: (uri) => new Promise((resolve, reject) => {
        try { resolve(new Uint8Array(fs.readFileSync(path.join(dir, decodeURIComponent(uri))))); } catch (e) { reject(e.toString()); }
      }),
    });
    const i = report.issues;
    const messages = i.messages.filter((m) => m.severity <= 1).map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`);
    console.log(JSON.stringify({ file, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos, hints: i.numHints, messages }));
    if (i.numErrors > 0 || i.numWarnings > 0) bad++;
  }
  process.exit(bad ? 1 : 0);
}
main().catch((e) => { console.error(e); process.exit(2); });
