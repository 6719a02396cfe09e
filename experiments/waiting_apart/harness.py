"""Experiment: does a bias with fire-dynamics features (and a free fire weight) beat the six-scene policy?"""
import sys, time, json
import numpy as np
from scipy import sparse
from dataclasses import replace
from firesim import environment
from firesim.environment import EpisodeSeeds, Layout, SimConfig, WorldModel
from firesim.market_control import MarketController, _allocate
from firesim.world import generate_world
from learner.evaluation import trial_seeds

EXTRA = ("exposure", "spread", "intensity", "value", "nb_exposure", "nb_near_fire", "fire_threat")

class Extra:
    """Per-batch static helpers for the extra features."""
    def __init__(self, layout):
        blocks, owner = [], []
        for e in range(layout.n_episodes):
            m = layout.model(e)
            k = m.fire_grid.kernel.tocoo()
            boc = m.fire_grid.building_of_cell
            cross = boc[k.row] != boc[k.col]
            blocks.append(sparse.csr_matrix((k.data[cross], (k.row[cross], k.col[cross])), shape=k.shape))
            owner.append(boc + layout.episode_b_start[e])
        self.K = sparse.block_diag(blocks, format="csr")
        self.KT = self.K.T.tocsr()
        self.owner = np.concatenate(owner)
        self.nb = int(layout.episode_b_start[-1])
        self.count = np.bincount(self.owner, minlength=self.nb)
        self.ign = layout.config.fire.ignition * 10.0
        from scipy.linalg import block_diag
        mats = []
        for e in range(layout.n_episodes):
            g = layout.model(e).geometry.gap
            mats.append(np.where(g <= 12.0, np.exp(-g / 4.0), 0.0))
        self.risk = sparse.block_diag(mats, format="csr")
        self.blur = sparse.block_diag([layout.model(e).geometry.blur * layout.model(e).geometry.relative_size[None, :] for e in range(layout.n_episodes)], format="csr")

    def __call__(self, state):
        I, F = state.intensity, state.fuel
        intact = ((F > 0) & (I == 0)).astype(float)
        heat_in = self.K @ I
        exposure = 1 - np.exp(-self.ign * np.bincount(self.owner, heat_in * intact, self.nb))
        out = I * (self.KT @ intact)
        spread = 1 - np.exp(-self.ign * np.bincount(self.owner, out, self.nb))
        inten = np.bincount(self.owner, I, self.nb) / self.count
        near = np.minimum(1.0, self.risk @ state.burning.astype(float))
        return np.column_stack([exposure, spread, inten, near])

class Controller(MarketController):
    def __init__(self, w9, wx, extra):
        super().__init__(None)
        self.w9, self.wx, self.extra = np.asarray(w9, float), np.asarray(wx, float), extra
    def decide(self, layout, state, episodes):
        episodes = np.asarray(episodes, dtype=np.int64)
        buf = self.price(layout, state, episodes)
        X = self.extra(state) if self.wx.any() else None
        for e in episodes:
            part = buf.task_slice(layout, e)
            b0 = int(layout.episode_b_start[e])
            bias = buf.features[part] @ self.w9
            if X is not None:
                F = buf.features[part]
                Xt = X[b0 + buf.tasks[part]]
                nb = 1.0 - F[:, 0]
                P = np.column_stack([Xt[:, :3], F[:, 1] * F[:, 2], nb * Xt[:, 0], nb * Xt[:, 3], F[:, 0] * F[:, 8]])
                bias = bias + P @ self.wx
            buf.bias[part] = bias
        targets = np.empty((episodes.size, layout.config.n_agents), dtype=np.int64)
        _allocate(layout.episode_b_start, episodes, buf.n_tasks, buf.tasks, state.burning, buf.travel, buf.features,
                  np.empty(0), False, buf.bias, layout.config.fire_reward, targets)
        return targets

_CACHE = {}
def layout_for(seeds):
    key = tuple(seeds)
    if key not in _CACHE:
        config = SimConfig()
        models = [WorldModel(generate_world(18, EpisodeSeeds.from_seed(s).world), config) for s in seeds]
        lay = Layout(models)
        _CACHE[key] = (lay, Extra(lay))
    return _CACHE[key]

def values(seeds, w9, wx, ticks=500):
    lay, extra = layout_for(seeds)
    c = Controller(w9, wx, extra)
    state = environment.reset(lay, seeds)
    for _ in range(ticks):
        state = environment.step(lay, state, c.decide(lay, state, lay.episodes))
    return np.array([environment.value_remaining(lay, state, e) for e in range(lay.n_episodes)])

class Committed(Controller):
    """Re-decides an episode only every `period` ticks or when its set of burning buildings changes."""
    period = 10
    def decide(self, layout, state, episodes):
        episodes = np.asarray(episodes, dtype=np.int64)
        if not hasattr(self, "_last"):
            self._last = np.full((layout.n_episodes, layout.config.n_agents), -1)
            self._when = np.full(layout.n_episodes, -10**9)
            self._fires = [None] * layout.n_episodes
        fresh = super().decide(layout, state, episodes)
        out = np.empty_like(fresh)
        for i, e in enumerate(episodes):
            fires = np.flatnonzero(state.burning[layout.buildings(e)]).tobytes()
            if state.tick - self._when[e] >= self.period or fires != self._fires[e]:
                self._last[e], self._when[e], self._fires[e] = fresh[i], state.tick, fires
            out[i] = self._last[e]
        return out

def values_committed(seeds, w9, wx, period=10, ticks=500):
    lay, extra = layout_for(seeds)
    c = Committed(w9, wx, extra); c.period = period
    state = environment.reset(lay, seeds)
    for _ in range(ticks):
        state = environment.step(lay, state, c.decide(lay, state, lay.episodes))
    return np.array([environment.value_remaining(lay, state, e) for e in range(lay.n_episodes)])
