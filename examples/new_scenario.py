"""Write a new scenario: start from a shipped one, change it, validate it, run the baseline.

A scenario is a YAML file (configs/scenarios/*.yaml; every field: docs/environment.md).
Validation names the file, the field and the allowed values.

    python examples/new_scenario.py [OUT.yaml]
"""

import sys
from pathlib import Path

import yaml

from hhamr_arch.util.shipped import shipped_path
from hhamr_env import ScenarioError, load_scenario
from hhamr_env.warehouse.core import WarehouseCore
from policies.baseline import BaselineController

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/wide-hall.yaml")
doc = yaml.safe_load(shipped_path("scenarios", "tiny.yaml").read_text(encoding="utf-8"))
doc.update(name="wide-hall", description="tiny with three robots and a second pillar")
doc["robots"]["count"] = 3
doc["obstacles"].append({"kind": "circle", "name": "pillar2", "center": [3.2, 1.2], "radius": 0.2})
out.parent.mkdir(parents=True, exist_ok=True)
out.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")

try:  # a mistake is reported with the file and the field path
    load_scenario(out, **{"battery.capacity": -1.0})
except ScenarioError as err:
    print("refused:", err)

core = WarehouseCore(load_scenario(out), n_envs=1, seed=0, auto_reset=False, max_cycles=300)
ctrl = BaselineController(core.scenario, 1)
obs = core.reset(seed=0)
ctrl.reset(obs, seed=0, start_pose=core.start_pose_estimate)
for _ in range(300):
    obs = core.step(ctrl.act(obs)).obs
print(f"{out}: {core.n_robots} robots, {core.episode_metrics()['deliveries'][0]} deliveries")
