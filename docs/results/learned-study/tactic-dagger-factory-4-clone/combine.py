"""Join the clone's evaluation with the DAgger preset's, after checking they ran the same episodes.

Run from the repository root; writes ``results-with-preset.csv`` beside this file and prints
each learned controller's agreement with the hand-crafted coordinator.
"""

import csv

import numpy as np

A = "docs/results/learned-study/tactic-dagger-factory-4/results.csv"
B = "docs/results/learned-study/tactic-dagger-factory-4-clone/results.csv"
OUT = "docs/results/learned-study/tactic-dagger-factory-4-clone/results-with-preset.csv"

with open(A, encoding="utf-8") as fa, open(B, encoding="utf-8") as fb:
    ra = list(csv.DictReader(fa))
    rb = list(csv.DictReader(fb))
dig = {int(r["episode"]): r["world_digest"] for r in ra if r["controller"] == "hand-crafted"}
assert all(dig[int(r["episode"])] == r["world_digest"] for r in rb), "episodes differ"
cols = list(ra[0].keys())
with open(OUT, "w", newline="", encoding="utf-8") as f:
    w = csv.DictWriter(f, fieldnames=cols)
    w.writeheader()
    for r in ra + rb:
        w.writerow({k: r.get(k, "") for k in cols})
for c in ["dagger-s0", "dagger-s1", "clone-s0"]:
    v = [float(r["handcrafted_agreement"]) for r in ra + rb if r["controller"] == c]
    print(c, "agreement", round(float(np.mean(v)), 3))
print("ok, digests equal")
