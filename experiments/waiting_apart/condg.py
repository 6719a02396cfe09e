"""Experiment: a sequential auction whose bias depends on what it has awarded so far (conditional features)."""
import numpy as np
from scipy.linalg import block_diag
from firesim import environment
from firesim.market_control import MarketController
import harness as h

NC = 5  # beside unserved fire, beside served fire, fire whose neighbour is guarded, guard beside guard, fire beside served fire
UNCAPPED = False
GATE = 'all'

class Cond(MarketController):
    def __init__(self, w9, wc, risk):
        super().__init__(None)
        self.w9, self.wc, self.risk = np.asarray(w9, float), np.asarray(wc, float), risk
    def decide(self, layout, state, episodes):
        episodes = np.asarray(episodes, dtype=np.int64)
        buf = self.price(layout, state, episodes)
        n_agents = layout.config.n_agents
        out = np.full((episodes.size, n_agents), -1, dtype=np.int64)
        for i, e in enumerate(episodes):
            part = buf.task_slice(layout, e)
            b0 = int(layout.episode_b_start[e]); count = part.stop - part.start
            if count == 0:
                continue
            tasks = buf.tasks[part]
            F = buf.features[part]
            lit = F[:, 0] > 0.5
            times = buf.travel[n_agents * b0:n_agents * b0 + n_agents * count].reshape(n_agents, count)
            wv = self.w9 if self.w9.size == 9 else (self.w9[:9] if lit.any() else self.w9[9:18])
            P = np.where(lit, layout.config.fire_reward, 0.0)[None, :] - times + (F @ wv)[None, :]
            R = self.risk[e][np.ix_(tasks, tasks)]
            wc = self.wc.copy()
            if self.w9.size == 20: wc[3] = self.w9[18] if lit.any() else self.w9[19]
            wc = wc if (GATE == 'all' or (GATE == 'idle') == (not lit.any())) else 0 * self.wc
            Rl, Ri = R * lit[None, :], R * (~lit)[None, :]  # risk from burning / intact columns
            served = np.zeros(count, bool); free = np.ones(n_agents, bool)
            for _ in range(min(n_agents, count)):
                s = served.astype(float)
                c = (wc[0] * np.minimum(1, Rl @ (1 - s)) * ~lit + wc[1] * np.minimum(1, Rl @ s) * ~lit
                     + wc[2] * np.minimum(1, Ri @ s) * lit + wc[3] * (Ri @ s if UNCAPPED else np.minimum(1, Ri @ s)) * ~lit
                     + wc[4] * np.minimum(1, Rl @ s) * lit)
                Q = P + c[None, :]
                Q[~free] = -np.inf; Q[:, served] = -np.inf
                k = int(np.argmax(Q))
                a, t = divmod(k, count)
                if not np.isfinite(Q[a, t]):
                    break
                out[i, a] = tasks[t]; free[a] = False; served[t] = True
        return out

_R = {}
def risk_for(seeds):
    key = tuple(seeds)
    if key not in _R:
        lay, _ = h.layout_for(seeds)
        _R[key] = [np.where(lay.model(e).geometry.gap <= 12.0, np.exp(-lay.model(e).geometry.gap / 4.0), 0.0)
                   for e in range(lay.n_episodes)]
    return _R[key]

def values(seeds, w9, wc, ticks=500):
    lay, _ = h.layout_for(seeds)
    c = Cond(w9, wc, risk_for(seeds))
    state = environment.reset(lay, seeds)
    for _ in range(ticks):
        state = environment.step(lay, state, c.decide(lay, state, lay.episodes))
    return np.array([environment.value_remaining(lay, state, e) for e in range(lay.n_episodes)])
