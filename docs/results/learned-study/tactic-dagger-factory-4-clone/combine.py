import csv, numpy as np
a = "docs/results/learned-study/tactic-dagger-factory-4/results.csv"
b = "docs/results/learned-study/tactic-dagger-factory-4-clone/results.csv"
out = "docs/results/learned-study/tactic-dagger-factory-4-clone/results-with-preset.csv"
ra = list(csv.DictReader(open(a))); rb = list(csv.DictReader(open(b)))
dig = {int(r["episode"]): r["world_digest"] for r in ra if r["controller"] == "hand-crafted"}
assert all(dig[int(r["episode"])] == r["world_digest"] for r in rb), "episodes differ"
cols = list(ra[0].keys())
with open(out, "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=cols); w.writeheader()
    for r in ra + rb: w.writerow({k: r.get(k, "") for k in cols})
for c in ["dagger-s0", "dagger-s1", "clone-s0"]:
    v = [float(r["handcrafted_agreement"]) for r in ra + rb if r["controller"] == c]
    print(c, "agreement", round(np.mean(v), 3))
print("ok, digests equal")
