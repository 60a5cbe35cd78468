"""Train PPO on the warehouse VecEnv with Stable-Baselines3 directly, then evaluate it.

One VecEnv slot per robot; the model observes one robot's raw observation (83 entries on
`tiny`). `hhamr eval` loads the saved zip as `sb3:PATH.zip` (SB3's loader unpickles it, so
it asks for --trust-run-folder: trust only your own files; docs/security.md).

    python examples/sb3_ppo.py [TIMESTEPS] [OUT_DIR]
"""

import shutil
import subprocess
import sys
from pathlib import Path

from stable_baselines3 import PPO

import hhamr_env

timesteps = int(sys.argv[1]) if len(sys.argv) > 1 else 20_000
out = Path(sys.argv[2] if len(sys.argv) > 2 else "out/sb3-ppo")
out.mkdir(parents=True, exist_ok=True)

# 8 warehouses x 2 robots = 16 slots; episode statistics (ep_rew_mean) are written by the
# VecEnv itself: do not wrap it in VecMonitor (see README, "Stable-Baselines3").
env = hhamr_env.WarehouseVecEnv("tiny", n_envs=8, seed=0)
model = PPO("MlpPolicy", env, n_steps=64, batch_size=256, seed=0, verbose=0, device="cpu")
model.learn(total_timesteps=timesteps)
model.save(out / "ppo_tiny.zip")

# the same model next to the baseline on paired seeds (report in OUT_DIR/eval)
# the hhamr command installed beside this Python (found even when its venv is not activated)
hhamr = shutil.which("hhamr", path=str(Path(sys.executable).parent)) or "hhamr"
cmd = [hhamr, "eval", "--scenario", "tiny", "--seeds", "2", "--minutes", "0.5", "--no-progress"]
cmd += ["--out", str(out / "eval"), "--trust-run-folder"]
cmd += ["--controllers", "baseline", f"ppo=sb3:{out / 'ppo_tiny.zip'}"]
subprocess.run(cmd, check=True)
print((out / "eval" / "report.md").read_text(encoding="utf-8")[:400])
