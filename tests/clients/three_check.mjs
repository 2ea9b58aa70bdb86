// Plays stylefill exports in three.js (BVHLoader + AnimationMixer, as web viewers do)
// and compares every joint's world position with stylefill's own FK.
//   node three_check.mjs EXPECTED.json
// EXPECTED.json (written by tests/portable_test.cpp):
//   {"tolerance_rel": r, "clips": [{"file", "height", "frame_time", "frames": [f...],
//     "positions": {"Joint": [[x, y, z] per frame in "frames"], ...}}]}
// Prints one JSON summary on stdout: three's revision, clip count, parse errors,
// non-finite positions, mismatches (distance > r x height; the first 20 listed), the
// worst distance / height, and the tracks three's PropertyBinding bound to no node (a
// joint name it reads as path syntax; its warnings are counted, not printed). Exit 0
// when there is no error, no mismatch and no unbound track, else 1.
import { readFileSync } from 'node:fs';
import * as THREE from 'three';
import { BVHLoader } from 'three/addons/loaders/BVHLoader.js';

const expected = JSON.parse(readFileSync(process.argv[2], 'utf8'));
const tol = expected.tolerance_rel;
const out = { three: THREE.REVISION, clips: 0, parse_errors: [], nonfinite: [], mismatches: [], mismatch_count: 0,
              worst_rel: 0, compared: 0, unbound_tracks: 0, warnings: [] };
console.warn = (...args) => {
  const text = args.join(' ');
  if (text.includes('No target node found for track')) out.unbound_tracks++;
  else if (out.warnings.length < 20) out.warnings.push(text);
};
const loader = new BVHLoader();
const p = new THREE.Vector3();

for (const clip of expected.clips) {
  out.clips++;
  let result;
  try {
    result = loader.parse(readFileSync(clip.file, 'utf8'));
  } catch (e) {
    out.parse_errors.push({ file: clip.file, error: String(e) });
    continue;
  }
  const bones = new Map();
  for (const b of result.skeleton.bones) if (b.name !== 'ENDSITE') bones.set(b.name, b);
  const root = result.skeleton.bones[0];
  const mixer = new THREE.AnimationMixer(root);
  const action = mixer.clipAction(result.clip);
  action.setLoop(THREE.LoopOnce);
  action.clampWhenFinished = true;
  action.play();
  clip.frames.forEach((frame, k) => {
    mixer.setTime(frame * clip.frame_time);
    root.updateMatrixWorld(true);
    for (const [name, want] of Object.entries(clip.positions)) {
      const bone = bones.get(name);
      if (!bone) {
        out.parse_errors.push({ file: clip.file, error: `joint ${name} is not a bone` });
        continue;
      }
      bone.getWorldPosition(p);
      if (![p.x, p.y, p.z].every(Number.isFinite)) {
        out.nonfinite.push({ file: clip.file, joint: name, frame });
        continue;
      }
      const w = want[k];
      const rel = Math.hypot(p.x - w[0], p.y - w[1], p.z - w[2]) / clip.height;
      out.compared++;
      out.worst_rel = Math.max(out.worst_rel, rel);
      if (rel > tol) {
        out.mismatch_count++;
        if (out.mismatches.length < 20) out.mismatches.push({ file: clip.file, joint: name, frame, distance_rel: rel });
      }
    }
  });
  mixer.uncacheRoot(root);
}
process.stdout.write(JSON.stringify(out) + '\n');
process.exit(out.parse_errors.length || out.nonfinite.length || out.mismatch_count || out.unbound_tracks ? 1 : 0);
