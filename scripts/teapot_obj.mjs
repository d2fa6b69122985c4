// Writes scenes/texture_types/teapot.obj: the Utah teapot (Martin Newell's 1975 Bézier patch
// data) tessellated by three.js's TeapotGeometry (MIT licence; three is pinned in
// package-lock.json), 6 segments a patch, size 0.5 (y up, about 2 × 1 × 1.3 units), with the lid
// and bottom, positions and normals rounded to 4 decimals. Run from the repository root:
//     node scripts/teapot_obj.mjs
import { writeFileSync } from 'node:fs';
import { TeapotGeometry } from 'three/examples/jsm/geometries/TeapotGeometry.js';

const g = new TeapotGeometry(0.5, 6, true, true, true, false, true);
const p = g.attributes.position.array;
const n = g.attributes.normal.array;
const f = (x) => (Math.abs(x) < 5e-5 ? 0 : x).toFixed(4).replace(/\.?0+$/, '');
const lines = ['# The Utah teapot (Martin Newell, 1975), tessellated by three.js TeapotGeometry (MIT): scripts/teapot_obj.mjs'];
for (let i = 0; i < p.length; i += 3) lines.push(`v ${f(p[i])} ${f(p[i + 1])} ${f(p[i + 2])}`);
for (let i = 0; i < n.length; i += 3) lines.push(`vn ${f(n[i])} ${f(n[i + 1])} ${f(n[i + 2])}`);
const idx = g.index.array;
for (let i = 0; i < idx.length; i += 3) {
  const [a, b, c] = [idx[i] + 1, idx[i + 1] + 1, idx[i + 2] + 1];
  lines.push(`f ${a}//${a} ${b}//${b} ${c}//${c}`);
}
writeFileSync('scenes/texture_types/teapot.obj', lines.join('\n') + '\n');
