"""Drive the PettingZoo parallel env with the paper's baseline controller.

The controller takes what the env gives: the dict of observations and, at reset, the infos
(they hold each robot's start pose, which its localiser starts from). It returns a dict of
actions for the same agents.

    python examples/pettingzoo_baseline.py [SCENARIO] [STEPS]
"""

import sys

import hhamr_env
from policies.baseline import BaselineController

scenario = sys.argv[1] if len(sys.argv) > 1 else "tiny"
steps = int(sys.argv[2]) if len(sys.argv) > 2 else 300

env = hhamr_env.parallel_env(scenario, max_cycles=steps)
ctrl = BaselineController(scenario, n_envs=1)  # one env: the PettingZoo env is a batch of one

obs, infos = env.reset(seed=0)
ctrl.reset(obs, infos, seed=0)  # start poses from infos["robot_i"]["start_pose"]
delivered = 0
while env.agents:
    actions = ctrl.act(obs)  # {"robot_0": array([v, w, grip]), ...}
    obs, rewards, terminations, truncations, infos = env.step(actions)
    delivered += sum(bool(info["delivered"]) for info in infos.values())

print(f"{scenario}: {delivered} deliveries in {steps} steps ({steps * env.core.dt:.0f} s)")
