"""DAgger with the pair term and idle-state labels: does the interaction's weight grow round after round?"""
import sys, json, time, numpy as np
from multiprocessing import Pool
from dataclasses import replace
from firesim import environment
from firesim.environment import SimConfig, Layout, WorldModel, EpisodeSeeds
from firesim.improvement import PlannerSettings
from firesim.market_control import MarketController
from firesim.simulation import make_simulation
from firesim.world import generate_world
from firesim.iteration import demonstrations_of
from firesim.demos import save_demos, bundled_path
from learner.evaluation import trial_seeds
from learner.mmp import MaxMarginPlanner
from scipy.stats import wilcoxon
import cem
from pairmmp import examples
from idlefull import FullIdle

import os
NOPAIR = bool(os.environ.get('NOPAIR'))

class PairMarket(MarketController):
    def __init__(self, w10):
        super().__init__(None)
        self.w9, self.wp = np.asarray(w10[:9], float), float(w10[9])
        self._R = {}
    def R(self, model):
        if id(model) not in self._R:
            g = model.geometry.gap
            self._R[id(model)] = (model, np.where(g <= 12.0, np.exp(-g / 4.0), 0.0))
        return self._R[id(model)][1]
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
            bias = F @ self.w9; buf.bias[part] = bias
            times = buf.travel[n_agents * b0:n_agents * b0 + n_agents * count].reshape(n_agents, count)
            P = np.where(lit, layout.config.fire_reward, 0.0)[None, :] - times + bias[None, :]
            if self.wp != 0.0:
                R = self.R(layout.model(e))[np.ix_(tasks, tasks)] * (~lit)[:, None] * (~lit)[None, :]
            free = np.ones(n_agents, bool); open_ = np.ones(count, bool); bonus = np.zeros(count)
            for _ in range(min(n_agents, count)):
                Q = P + bonus[None, :]; Q[~free] = -np.inf; Q[:, ~open_] = -np.inf
                k = int(np.argmax(Q)); a, t = divmod(k, count)
                out[i, a] = tasks[t]; free[a] = False; open_[t] = False
                if self.wp != 0.0:
                    bonus += self.wp * R[t]
        return out

def label_job(args):
    index, seed, w = args
    student = PairMarket(w)
    planner = FullIdle(None, PlannerSettings(samples=64)); planner._controller = PairMarket(w)
    sim = make_simulation(seed, replace(SimConfig(), ticks=500), policy=student)
    labels, busy, idle = [], 0, 0
    for _ in range(500):
        if sim.tick % 25 == 12:
            burning = sim.burning.any()
            if (burning and busy < 4) or (not burning and idle < 4):
                alloc = planner.plan(sim.layout, sim.state, 0)
                busy += burning; idle += not burning
                labels.append({"tick": sim.tick, "health": sim.health.tolist(), "burning": sim.burning.astype(int).tolist(),
                               "agents": sim.positions.tolist(), "allocation": alloc.tolist()})
        sim.step()
    return {"trial": index, "seed": seed, "labels": labels}

_LAY = {}
def values(seed, w):
    seeds = trial_seeds(seed, 100)
    if seed not in _LAY:
        config = SimConfig()
        _LAY[seed] = Layout([WorldModel(generate_world(18, EpisodeSeeds.from_seed(s).world), config) for s in seeds])
    lay = _LAY[seed]; c = PairMarket(w)
    state = environment.reset(lay, seeds)
    for _ in range(500):
        state = environment.step(lay, state, c.decide(lay, state, lay.episodes))
    return np.array([environment.value_remaining(lay, state, e) for e in range(lay.n_episodes)])

def eval_job(args):
    return values(*args)

if __name__ == "__main__":
    out = sys.argv[1]; rounds = int(sys.argv[2])
    w = np.concatenate([cem.W0, [0.0]]); demo_paths = []
    with Pool(2) as pool:
        ref = pool.map(eval_job, [(29, w), (7, w)]); print("round 0", ref[0].mean(), ref[1].mean(), flush=True)
        for k in range(1, rounds + 1):
            t0 = time.time()
            seeds = trial_seeds(int(os.environ.get("LABEL_BASE", "1000")) + k, 12)
            rows = pool.map(label_job, [(i, s, w) for i, s in enumerate(seeds)])
            path = f"{out}_r{k}.yaml"; save_demos(demos_of := demonstrations_of(rows, k), path); demo_paths.append(path)
            ex = examples([bundled_path()] + demo_paths)
            if NOPAIR:
                ex = [replace(e, R=0 * e.R) for e in ex]
            w = MaxMarginPlanner(iterations=1000, regularization=0.0, step_size=20.0, schedule="constant", loss_scale=10.0,
                                 initial_weights=w).fit(ex).weights_
            v29, v7 = pool.map(eval_job, [(29, w), (7, w)])
            res = []
            for v, r in ((v29, ref[0]), (v7, ref[1])):
                d = v - r; res.append(f"{v.mean():.4f} {d.mean():+.4f} {(d > 0).sum()}/{(d < 0).sum()} p {wilcoxon(v, r).pvalue:.2g}")
            print(f"round {k}: {len(demos_of)} labels, {len(ex)} examples, w {np.round(w, 1).tolist()}; seed 29 {res[0]}; seed 7 {res[1]}; {time.time() - t0:.0f} s", flush=True)
            json.dump(w.tolist(), open(f"{out}_r{k}.json", "w"))
