"""Policy-gradient baselines on ``pathplan/Plan-v0`` against the paper's rule, same world, same episodes.

Agents (all scored by the paper's episode reward R, Sect. 4.1):

* ``paper``: the paper's REINFORCE on ``b`` (Eq. 16), through ``pathplan learn``'s library API;
* ``linear``: softmax over the env's term matrix ``info["terms"]``, ``pi ~ exp(-E theta / T)`` -
  the paper's policy family - with a running-mean baseline and Adam;
* ``mlp``: a NumPy MLP (one tanh layer) from the env's generic observation to K logits,
  REINFORCE with a running-mean baseline and Adam;
* ``ppo``: stable-baselines3's PPO (``pip install -e '.[sb3]'``), skipped if not installed.

Each agent runs in its own process. Writes ``curves.png`` and prints a table of mean R per
10 % window of episodes and the wall time of each agent.

    .venv/bin/python benchmarks/baseline_pg.py --episodes 20000 --out runs/baseline
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

AGENTS = ("paper", "linear", "mlp", "ppo")


class Adam:
    """Adam ascent on a list of arrays (in place)."""

    def __init__(self, params: list[np.ndarray], lr: float) -> None:
        self.p, self.lr, self.t = params, lr, 0
        self.m = [np.zeros_like(x) for x in params]
        self.v = [np.zeros_like(x) for x in params]

    def ascend(self, grads: list[np.ndarray]) -> None:
        self.t += 1
        for p, g, m, v in zip(self.p, grads, self.m, self.v):
            m += 0.1 * (g - m)
            v += 0.001 * (g * g - v)
            p += self.lr * (m / (1 - 0.9**self.t)) / (np.sqrt(v / (1 - 0.999**self.t)) + 1e-8)


def softmax(z: np.ndarray) -> np.ndarray:
    e = np.exp(z - z.max())
    return e / e.sum()


def paper(world: str, episodes: int, seed: int) -> np.ndarray:
    from pathplan_cli import config
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn.reinforce import LearnerState, run
    from pathplan_cli.learn.runner import runner_for

    w = config.load_world(world)
    e = config.with_overrides(config.load_experiment("paper"), episodes=episodes, seed=seed)
    scene = Scene.build(w, e)
    runner, _ = runner_for(scene, e)
    R: list[float] = []
    run(scene, e, LearnerState.start(e), episodes, runner=runner, on_chunk=lambda b, s: R.extend(b.R[: b.n]))
    return np.array(R)


def linear(world: str, episodes: int, seed: int) -> np.ndarray:
    from pathplan_cli.env import PlanEnv

    env = PlanEnv(world)
    T = env.experiment.policy.temperature
    theta = np.array(env.experiment.objective.weights, dtype=float)
    opt, rng, base = Adam([theta], lr=0.01), np.random.default_rng(seed), 0.0
    R = np.zeros(episodes)
    for k in range(episodes):
        _, info = env.reset(seed=seed + k)
        grad, done = np.zeros(3), False
        while not done:
            E = info["terms"]
            p = softmax(-(E @ theta) / T)
            i = int(rng.choice(len(p), p=p))
            grad += -(E[i] - p @ E) / T  # d log pi / d theta (Eq. 14)
            _, _, term, trunc, info = env.step(i)
            done = term or trunc
        R[k] = info["R"]
        base += max(1 / (k + 1), 1e-3) * (R[k] - base)
        opt.ascend([(R[k] - base) * grad])
    return R


def mlp(world: str, episodes: int, seed: int, hidden: int = 64) -> np.ndarray:
    from pathplan_cli.env import PlanEnv

    env = PlanEnv(world)
    lo, hi = env.observation_space.low.astype(float), env.observation_space.high.astype(float)
    mid, half = (hi + lo) / 2, (hi - lo) / 2  # scale every field to [-1, 1]
    rng = np.random.default_rng(seed)
    n_in, K = env.observation_space.shape[0], env.action_space.n
    W1 = rng.normal(0, 1 / np.sqrt(n_in), (n_in, hidden))
    b1, W2, b2 = np.zeros(hidden), np.zeros((hidden, K)), np.zeros(K)  # a uniform policy at first
    opt, base = Adam([W1, b1, W2, b2], lr=1e-3), 0.0
    R = np.zeros(episodes)
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        xs, hs, gs, done = [], [], [], False
        while not done:
            x = (obs - mid) / half
            h = np.tanh(x @ W1 + b1)
            p = softmax(h @ W2 + b2)
            i = int(rng.choice(K, p=p))
            g = -p
            g[i] += 1.0  # d log pi / d logits
            xs.append(x), hs.append(h), gs.append(g)
            obs, _, term, trunc, info = env.step(i)
            done = term or trunc
        R[k] = info["R"]
        adv = R[k] - base
        base += max(1 / (k + 1), 1e-3) * (R[k] - base)
        X, H, G = np.array(xs), np.array(hs), np.array(gs) * adv
        dH = (G @ W2.T) * (1 - H * H)
        opt.ascend([X.T @ dH, dH.sum(0), H.T @ G, G.sum(0)])
    return R


def ppo(world: str, episodes: int, seed: int) -> np.ndarray | None:
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import StopTrainingOnMaxEpisodes
    except ImportError:
        return None
    import gymnasium

    from pathplan_cli.env import PlanEnv

    R: list[float] = []

    class Record(gymnasium.Wrapper):
        def step(self, action):
            out = super().step(action)
            if out[2] or out[3]:
                R.append(out[4]["R"])
            return out

    env = Record(PlanEnv(world))
    model = PPO("MlpPolicy", env, seed=seed, verbose=0)
    steps = episodes * env.unwrapped.scene.max_steps
    model.learn(total_timesteps=steps, callback=StopTrainingOnMaxEpisodes(episodes))
    return np.array(R[:episodes])


def timed(name: str, world: str, episodes: int, seed: int) -> tuple[str, np.ndarray | None, float]:
    t0 = time.perf_counter()
    R = globals()[name](world, episodes, seed)
    return name, R, time.perf_counter() - t0


def windows(R: np.ndarray, n: int = 10) -> np.ndarray:
    return np.array([c.mean() for c in np.array_split(R, n)])


def plot(results: dict[str, np.ndarray], path: Path, world: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    for name, R in results.items():
        w = max(1, len(R) // 50)
        m = R[: len(R) // w * w].reshape(-1, w).mean(axis=1)
        ax.plot((np.arange(len(m)) + 0.5) * w, m, label=name)
    ax.set_xlabel("episode")
    ax.set_ylabel(f"mean R per {w:,} episodes")
    ax.set_title(f"{world}: the paper's rule and policy-gradient baselines")
    ax.legend()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="fig1")
    ap.add_argument("--episodes", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--agents", default=",".join(AGENTS), help="comma-separated subset of " + ", ".join(AGENTS))
    ap.add_argument("--out", type=Path, default=Path("runs/baseline"))
    args = ap.parse_args()
    names = [a for a in args.agents.split(",") if a]
    if unknown := set(names) - set(AGENTS):
        ap.error(f"unknown agents: {', '.join(sorted(unknown))}")
    args.out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=len(names)) as pool:
        jobs = [pool.submit(timed, n, args.world, args.episodes, args.seed) for n in names]
        done = [j.result() for j in jobs]
    results, walls = {}, {}
    for name, R, wall in done:
        if R is None:
            print(f"{name}: skipped (stable-baselines3 is not installed: pip install -e '.[sb3]')")
            continue
        results[name], walls[name] = R, wall
        np.save(args.out / f"R_{name}.npy", R)
    plot(results, args.out / "curves.png", args.world)
    print(f"\n{args.world}, {args.episodes:,} episodes, seed {args.seed}: mean R per 10 % window\n")
    print("| agent | " + " | ".join(f"{10 * i}-{10 * i + 10} %" for i in range(10)) + " | wall [s] |")
    print("| --- " * 12 + "|")
    for name, R in results.items():
        print(f"| {name} | " + " | ".join(f"{m:.2f}" for m in windows(R)) + f" | {walls[name]:.0f} |")
    print(f"\ncurves: {args.out / 'curves.png'}")


if __name__ == "__main__":
    main()
