"""Reads stylefill's npz export as learning code would (numpy.load, no pickle) and checks
it against what stylefill itself computed for the same corpus (tests/npz_test.cpp):
world joint positions by forward kinematics from the quaternions and translations,
foot contacts, captured-only statistics, and eval's held-out split.

usage: check_npz.py EXPORT.npz REFDIR   (prints a JSON summary; exit 1 on a mismatch)
REFDIR holds ref.json, positions.f64 (frames x joints x 3) and contacts.u8 (frames x feet).
"""
import json
import sys

import numpy as np


def quat_to_matrix(q):
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - w * z)
    m[..., 0, 2] = 2 * (x * z + w * y)
    m[..., 1, 0] = 2 * (x * y + w * z)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - w * x)
    m[..., 2, 0] = 2 * (x * z - w * y)
    m[..., 2, 1] = 2 * (y * z + w * x)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def forward_kinematics(rotations, translations, parents):
    frames, joints = rotations.shape[:2]
    local = quat_to_matrix(rotations)
    world_r = np.empty((frames, joints, 3, 3))
    world_p = np.empty((frames, joints, 3))
    for j in range(joints):
        p = parents[j]
        if p < 0:
            world_r[:, j] = local[:, j]
            world_p[:, j] = translations[:, j]
        else:
            world_p[:, j] = world_p[:, p] + np.einsum("fab,fb->fa", world_r[:, p], translations[:, j])
            world_r[:, j] = world_r[:, p] @ local[:, j]
    return world_p


def clip_rows(z, positions):
    start, frames = z["clip_start"], z["clip_frames"]
    return np.concatenate([np.arange(start[i], start[i] + frames[i]) for i in positions]) if len(positions) else np.array([], int)


def velocity_rows(z, positions):
    out = []
    for i in positions:
        s, n = z["clip_start"][i], z["clip_frames"][i]
        root = z["root_position"][s:s + n]
        out.append((root[1:] - root[:-1]) / z["frame_time"][i])
    return np.concatenate(out) if out else np.zeros((0, 3))


def check_stats(z, prefix, positions, failures):
    captured = [i for i in positions if z["clip_origin"][i] == "captured"]
    rows = z["rotations"][clip_rows(z, captured)]
    vel = velocity_rows(z, captured)
    want = {"rotations_mean": rows.mean(axis=0), "rotations_std": rows.std(axis=0),
            "root_velocity_mean": vel.mean(axis=0), "root_velocity_std": vel.std(axis=0)}
    worst = 0.0
    for key, value in want.items():
        got = z[prefix + key]
        err = float(np.max(np.abs(got - value) / np.maximum(1.0, np.abs(value))))
        worst = max(worst, err)
        if err > 1e-9:
            failures.append(f"{prefix}{key}: off by {err:.3g} from the captured clips' own statistics")
    return worst


def main():
    z = np.load(sys.argv[1], allow_pickle=False)
    ref = json.load(open(sys.argv[2] + "/ref.json"))
    failures = []
    summary = {}
    manifest = json.loads(z["manifest"].item())
    summary["format"] = manifest["format"]
    summary["clips"] = int(len(z["clip_id"]))
    if list(z["clip_id"]) != ref["clip_ids"]:
        failures.append("clip order differs from the corpus's")

    # Positions: FK of the export against stylefill's FK of the stored clips.
    rotations, translations = z["rotations"], z["translations"]
    summary["unit_quaternions"] = float(np.max(np.abs(np.linalg.norm(rotations, axis=2) - 1)))
    frames, joints = rotations.shape[:2]
    expect = np.fromfile(sys.argv[2] + "/positions.f64").reshape(frames, joints, 3)
    world = forward_kinematics(rotations, translations, z["joint_parents"])
    worst = 0.0
    for i in range(len(z["clip_id"])):
        s, n = z["clip_start"][i], z["clip_frames"][i]
        err = float(np.max(np.abs(world[s:s + n] - expect[s:s + n]))) / ref["heights"][i]
        worst = max(worst, err)
    summary["worst_position_error_heights"] = worst
    if worst > 1e-9:
        failures.append(f"FK from the quaternions is {worst:.3g} skeleton heights off")
    root = z["root_position"]
    if float(np.max(np.abs(root - world[:, int(z["root_joint"])]))) > 1e-9 * min(ref["heights"]):
        failures.append("root_position is not the root joint's world position")

    # Contacts: the foot cleanup's rule, as stylefill computed it.
    expect_c = np.fromfile(sys.argv[2] + "/contacts.u8", dtype=np.uint8).reshape(z["contacts"].shape).astype(bool)
    summary["contact_mismatches"] = int(np.sum(expect_c != z["contacts"]))
    summary["planted_fraction"] = float(z["contacts"].mean())
    if summary["contact_mismatches"]:
        failures.append(f"{summary['contact_mismatches']} contact flags differ from the foot cleanup's")

    # Statistics: captured clips only; generated clips would move them.
    everything = list(range(len(z["clip_id"])))
    summary["stats_error"] = check_stats(z, "", everything, failures)
    all_rows = z["rotations"].reshape(frames, -1).mean(axis=0).reshape(joints, 4)
    summary["generated_shift"] = float(np.max(np.abs(all_rows - z["rotations_mean"])))
    if "generated" in set(z["clip_origin"]) and summary["generated_shift"] < 1e-6:
        failures.append("the statistics do not move when generated clips are left out: were they left out?")

    # The rig: each clip's stored OFFSETs through clip_skeleton.
    offsets = z["skeleton_offsets"][z["clip_skeleton"]]
    if not np.array_equal(offsets, np.array(ref["offsets"])):
        failures.append("skeleton_offsets[clip_skeleton] are not the clips' stored OFFSETs")
    summary["skeletons"] = int(len(z["skeleton_offsets"]))

    # Split: eval's folds, hidden clips and partitions; train leaves out every generated
    # clip of a hidden clip's style (its style database held the hidden clips) and any
    # derived from a hidden clip.
    folds = manifest["split"] or []
    summary["folds"] = {}
    if sorted(f["name"] for f in folds) != sorted(ref["split"].keys()):
        failures.append(f"folds {[f['name'] for f in folds]} are not eval's {sorted(ref['split'].keys())}")
    for f in folds:
        name = f["name"]
        want = ref["split"].get(name, {})
        test = list(z[f"split/{name}/test"])
        train = list(z[f"split/{name}/train"])
        if test != want.get("test") or f["partition"] != want.get("partition"):
            failures.append(f"fold {name}: test clips or partition differ from eval's")
        hidden = {int(z["clip_id"][i]) for i in test}
        hidden_styles = {str(z["clip_style"][i]) for i in test}
        expect_train = []
        for i in everything:
            if i in test:
                continue
            if z["clip_origin"][i] == "generated":
                prov = manifest["clips"][i].get("provenance")
                if not prov or str(z["clip_style"][i]) in hidden_styles or prov["wasDerivedFrom"]["id"] in hidden:
                    continue
            expect_train.append(i)
        if train != expect_train:
            failures.append(f"fold {name}: train is not every clip but the hidden ones and the fills that read them")
        check_stats(z, f"split/{name}/", train, failures)
        summary["folds"][name] = {"partition": f["partition"], "test": len(test), "train": len(train)}

    summary["failures"] = failures
    print(json.dumps(summary))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
