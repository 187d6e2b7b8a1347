// A .glb checked by the glTF validator (npm's gltf-validator): no error, no warning.
// usage: node validate_glb.mjs FILE.glb   (NODE_PATH: the build's view/web/node_modules)
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const validator = require('gltf-validator');
const file = process.argv[2];
const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), { maxIssues: 50 });
const { numErrors, numWarnings, numInfos, messages } = report.issues;
for (const m of messages) console.log(`${['error', 'warning', 'info', 'hint'][m.severity]} ${m.code} ${m.pointer || ''}: ${m.message}`);
console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos; `
  + `${report.info.nodeCount ?? report.info.totalNodeCount ?? '?'} nodes, ${report.info.animationCount} animations`);
process.exit(numErrors === 0 && numWarnings === 0 ? 0 : 1);
