"""Hand-set: guards apart while busy (adjacent, as before) and a longer-range spread while idle
(centroid distance d: w_idle * exp(-d / L) within 3L): does a richer class clear the hand-set ceiling?"""
import sys, json, numpy as np
from multiprocessing import Pool
from firesim import environment
from firesim.environment import SimConfig, Layout, WorldModel, EpisodeSeeds
from firesim.market_control import MarketController
from firesim.world import generate_world
from learner.evaluation import trial_seeds
from scipy.stats import wilcoxon
import cem

class Spread(MarketController):
    def __init__(self, w9, wb, wi, L):
        super().__init__(None)
        self.w9, self.wb, self.wi, self.L = np.asarray(w9, float), wb, wi, L
        self._K = {}
    def kernels(self, model):
        if id(model) not in self._K:
            g = model.geometry.gap
            c = np.array([b.centroid for b in model.world.buildings])
            d = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
            idle = np.where(d <= 3 * self.L, np.exp(-d / self.L), 0.0) if self.L > 0 else np.where(g <= 12.0, np.exp(-g / 4.0), 0.0)
            np.fill_diagonal(idle, 0.0)
            self._K[id(model)] = (model, np.where(g <= 12.0, np.exp(-g / 4.0), 0.0), idle)
        return self._K[id(model)][1:]
    def decide(self, layout, state, episodes):
        episodes = np.asarray(episodes, dtype=np.int64)
        buf = self.price(layout, state, episodes)
        n_agents = layout.config.n_agents
        out = np.full((episodes.size, n_agents), -1, dtype=np.int64)
        for i, e in enumerate(episodes):
            part = buf.task_slice(layout, e); b0 = int(layout.episode_b_start[e]); count = part.stop - part.start
            if count == 0:
                continue
            tasks, F = buf.tasks[part], buf.features[part]
            lit = F[:, 0] > 0.5
            times = buf.travel[n_agents * b0:n_agents * b0 + n_agents * count].reshape(n_agents, count)
            P = np.where(lit, layout.config.fire_reward, 0.0)[None, :] - times + (F @ self.w9)[None, :]
            busy_k, idle_k = self.kernels(layout.model(e))
            if lit.any():
                R, w = busy_k[np.ix_(tasks, tasks)] * (~lit)[:, None] * (~lit)[None, :], self.wb
            else:
                R, w = idle_k[np.ix_(tasks, tasks)], self.wi
            free = np.ones(n_agents, bool); open_ = np.ones(count, bool); bonus = np.zeros(count)
            for _ in range(min(n_agents, count)):
                Q = P + bonus[None, :]; Q[~free] = -np.inf; Q[:, ~open_] = -np.inf
                k = int(np.argmax(Q)); a, t = divmod(k, count)
                out[i, a] = tasks[t]; free[a] = False; open_[t] = False
                bonus += w * R[t]
        return out

_LAY = {}
def values(args):
    seed, w9, wb, wi, L = args
    seeds = trial_seeds(seed, 100)
    if seed not in _LAY:
        _LAY[seed] = Layout([WorldModel(generate_world(18, EpisodeSeeds.from_seed(s).world), SimConfig()) for s in seeds])
    lay = _LAY[seed]; c = Spread(w9, wb, wi, L)
    state = environment.reset(lay, seeds)
    for _ in range(500):
        state = environment.step(lay, state, c.decide(lay, state, lay.episodes))
    return np.array([environment.value_remaining(lay, state, e) for e in range(lay.n_episodes)])

if __name__ == "__main__":
    configs = json.loads(sys.argv[1])  # [[fire, wb, wi, L], ...]
    seeds = [int(s) for s in sys.argv[2].split(",")]
    jobs = []
    for s in seeds:
        jobs.append((s, cem.W0.tolist(), 0.0, 0.0, 0))
        for f, wb, wi, L in configs:
            w9 = cem.W0.copy(); w9[0] = f; jobs.append((s, w9.tolist(), wb, wi, L))
    with Pool(2) as pool:
        vals = pool.map(values, jobs)
    n = len(configs) + 1
    for i, (j, v) in enumerate(zip(jobs, vals)):
        if i % n == 0:
            print(j[0], "six-scene", round(v.mean(), 4), flush=True); continue
        ref = vals[(i // n) * n]; d = v - ref
        print(j[0], configs[i % n - 1], round(v.mean(), 4), f"{d.mean():+.4f}", (d > 0).sum(), (d < 0).sum(), f"p {wilcoxon(v, ref).pvalue:.2g}", flush=True)
