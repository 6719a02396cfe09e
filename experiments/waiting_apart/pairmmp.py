"""MMP with one pairwise feature: two served intact buildings within 12 m (exp(-gap/4))."""
import sys, json, numpy as np, cem
from dataclasses import dataclass
from firesim.demos import ScenePricer, load_demos, bundled_path
from learner.mmp import MaxMarginPlanner
from market import UNASSIGNED

@dataclass(frozen=True)
class PairExample:
    base: np.ndarray; features: np.ndarray; demonstrated: np.ndarray; R: np.ndarray
    def _phi(self, alloc):
        s = alloc[alloc != UNASSIGNED]
        pair = 0.5 * self.R[np.ix_(s, s)].sum()
        return np.concatenate([self.features[s].sum(axis=0), [pair]])
    def demonstrated_features(self):
        return self._phi(self.demonstrated)
    def _solve(self, profits, wp):
        n_a, n_t = profits.shape
        out = np.full(n_a, UNASSIGNED); bonus = np.zeros(n_t); free = np.ones(n_a, bool); open_ = np.ones(n_t, bool)
        for _ in range(min(n_a, n_t)):
            Q = profits + bonus[None, :]; Q[~free] = -np.inf; Q[:, ~open_] = -np.inf
            k = int(np.argmax(Q)); a, t = divmod(k, n_t)
            if not np.isfinite(Q[a, t]): break
            out[a] = t; free[a] = False; open_[t] = False; bonus += wp * self.R[t]
        return out
    def hamming(self, alloc):
        return float(len(set(self.demonstrated.tolist()) - set(alloc[alloc != UNASSIGNED].tolist())))
    def _base(self, alloc):
        ag = np.flatnonzero(alloc != UNASSIGNED); return float(self.base[ag, alloc[ag]].sum())
    def loss_augmented(self, w, loss_scale=1.0):
        profits = self.base + (self.features @ w[:-1])[None, :]
        wrong = np.ones_like(profits); wrong[:, self.demonstrated] = 0.0
        alloc = self._solve(profits + loss_scale * wrong, w[-1])
        return self._phi(alloc), loss_scale * self.hamming(alloc), self._base(alloc) - self._base(self.demonstrated)
    def predict(self, w):
        return self._solve(self.base + (self.features @ w[:-1])[None, :], w[-1])
    def agreement(self, alloc):
        return 1.0 - self.hamming(np.asarray(alloc)) / len(self.demonstrated)
    @property
    def decisions(self): return len(self.demonstrated)

def examples(paths):
    pricer = ScenePricer(); out = []
    for p in paths:
        for d in load_demos(p).demonstrations:
            m = pricer.price(d.scene); model = pricer.model(d.scene.world)
            col = {int(b): j for j, b in enumerate(m.tasks)}
            g = model.geometry.gap[np.ix_(m.tasks, m.tasks)]
            intact = ~d.scene.burning[m.tasks]
            R = np.where(g <= 12.0, np.exp(-g / 4.0), 0.0) * intact[:, None] * intact[None, :]
            out.append(PairExample(m.base, m.features.values, np.array([col[int(b)] for b in d.allocation]), R))
    return out

if __name__ == "__main__":
    ex = examples([bundled_path(), sys.argv[1]])
    for it, step, reg in [(1000, 20.0, 0.0)]:
        p = MaxMarginPlanner(iterations=it, regularization=reg, step_size=step, schedule="constant", loss_scale=10.0,
                             initial_weights=np.concatenate([cem.W0, [0.0]])).fit(ex)
        print(it, step, np.round(p.weights_, 2).tolist(), round(p.train_agreement_, 3), round(p.final_objective_, 2), flush=True)
