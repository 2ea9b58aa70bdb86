#!/usr/bin/env python3
"""The default-selection rule, applied to an eval.json (stylefill eval --report DIR).

The rule, fixed before the variants are read:
  1. Eligible: every method but identity and copy that, on the dev split, keeps its
     action (content judge, >= 0.9x the unchanged input's rate) under both the action
     and the family protocol, and under the family protocol has jerk <= 1.25x and
     low-foot speed <= 1.25x the hidden real clips'.
  2. Score: the mean dev recognition over the protocols (action, family) and the four
     judges (ridge, ridge-posture, ridge-dynamics, knn).
  3. The default moves to the best eligible method only when its score beats the
     current default's by more than MARGIN points (2.0: about two dev cells), whether or
     not the current default is eligible itself.
Test figures are printed beside, and used for nothing.

Usage: select-default.py EVAL_JSON [--current core] [--markdown]
"""
import argparse
import json

JUDGES = ["ridge", "ridge-posture", "ridge-dynamics", "knn"]
PROTOCOLS = ["action", "family"]
MARGIN = 2.0
LIMIT = 1.25


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("eval_json")
    ap.add_argument("--current", default="core")
    ap.add_argument("--markdown", action="store_true")
    a = ap.parse_args()
    j = json.load(open(a.eval_json))
    rows = j["summary"] + j["robustness"]
    at = {}
    for r in rows:
        if r["restricted_k"] == 0:
            at[(r["protocol"], r["split"], r["judge"], r["method"])] = r
    methods = []
    for r in j["summary"]:
        if r["method"] not in methods:
            methods.append(r["method"])

    def score(m, split):
        v = [at[(p, split, jn, m)]["recognition"] for p in PROTOCOLS for jn in JUDGES if (p, split, jn, m) in at]
        return 100 * sum(v) / len(v) if len(v) == len(PROTOCOLS) * len(JUDGES) else None

    def eligible(m):
        why = []
        for p in PROTOCOLS:
            r = at.get((p, "dev", "ridge", m))
            if r is None:
                return ["not run under " + p]
            if not r["keeps_action"]:
                why.append("loses its action (" + p + ")")
        r = at[("family", "dev", "ridge", m)]
        if r["jerk_real"] > 0 and r["jerk_output"] > LIMIT * r["jerk_real"]:
            why.append("jerk %.2fx" % (r["jerk_output"] / r["jerk_real"]))
        if r["low_foot_real"] > 0 and r["low_foot_output"] > LIMIT * r["low_foot_real"]:
            why.append("low-foot %.2fx" % (r["low_foot_output"] / r["low_foot_real"]))
        return why

    table = []
    for m in methods:
        if m in ("identity", "copy"):
            continue
        d, t = score(m, "dev"), score(m, "test")
        if d is None:
            continue
        fam = at[("family", "dev", "ridge", m)]
        table.append((m, d, t, eligible(m), fam))
    table.sort(key=lambda x: -x[1])
    cur = next((x for x in table if x[0] == a.current), None)
    best = next((x for x in table if not x[3]), None)
    if a.markdown:
        print("| method | dev score | test score | family dev: ridge / content / jerk / low-foot (x real) | eligible |")
        print("|---|---|---|---|---|")
    for m, d, t, why, fam in table:
        jr = fam["jerk_output"] / fam["jerk_real"] if fam["jerk_real"] else 0
        lf = fam["low_foot_output"] / fam["low_foot_real"] if fam["low_foot_real"] else 0
        cols = (m, d, t, 100 * fam["recognition"], 100 * fam["content"], jr, lf, "; ".join(why) or "yes")
        if a.markdown:
            print("| `%s` | %.1f | %.1f | %.1f%% / %.0f%% / %.2f / %.2f | %s |" % cols)
        else:
            print("%-46s dev %5.1f  test %5.1f  family dev ridge %5.1f%% content %3.0f%% jerk %.2f low-foot %.2f  %s" % cols)
    if cur is None or best is None:
        print("rule: no decision (current default or an eligible method missing)")
        return
    # Step 3 as stated: a move needs the margin, also when the current default is not
    # eligible itself (a lower score is never a reason to move).
    moves = best[0] != cur[0] and best[1] > cur[1] + MARGIN
    print("rule: best eligible %s (dev %.1f); current %s (dev %.1f%s) -> default %s" %
          (best[0], best[1], cur[0], cur[1], ", not eligible: " + "; ".join(cur[3]) if cur[3] else "",
           best[0] if moves else cur[0]))


if __name__ == "__main__":
    main()
