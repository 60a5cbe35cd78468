"""Run the baseline with a custom behaviour added to a submission in YAML.

Files next to this one: slow_near_obstacles.py (the behaviour's code, registered by name),
behaviours.yaml (extends the shipped behaviours and adds it to go_to_dock) and controller.yaml
(extends the shipped baseline controller with that behaviours file). The same from the shell:

    hhamr run --scenario tiny --controller baseline --allow-import slow_near_obstacles
        --controller-arg config=examples/custom_behaviour/controller.yaml
"""

from pathlib import Path

from hhamr_arch.config import allow_imports
from hhamr_env.warehouse.core import WarehouseCore
from policies.baseline import BaselineController

here = Path(__file__).parent
allow_imports("slow_near_obstacles")  # your own code: imported only once you allow it

core = WarehouseCore("tiny", n_envs=1, seed=0, auto_reset=False, max_cycles=300)
ctrl = BaselineController(core.scenario, 1, config=here / "controller.yaml")
print("behaviours:", ", ".join(ctrl.behaviour_names))

obs = core.reset(seed=0)
ctrl.reset(obs, seed=0, start_pose=core.start_pose_estimate)
slow = ctrl.system.behaviour_index["slow"]
peak = 0.0
for _ in range(300):
    obs = core.step(ctrl.act(obs)).obs
    peak = max(peak, float(ctrl.system.info.effective_motivation[..., slow].max()))
print(f"deliveries: {core.episode_metrics()['deliveries'][0]}, peak 'slow' motivation {peak:.2f}")
