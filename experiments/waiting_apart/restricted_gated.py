"""MMP on three free weights (fire, guards' interaction while busy, while idle), the rest held at the
six-scene policy's, on given label files; then 100 fresh paired trials of the result (seeds 29, 7)."""
import sys, json, numpy as np
from dataclasses import dataclass
from multiprocessing import Pool
import cem, condg
from firesim.demos import bundled_path
from learner.mmp import MaxMarginPlanner
from learner.evaluation import trial_seeds
from pairmmp import examples, PairExample
from scipy.stats import wilcoxon
condg.UNCAPPED = True

@dataclass(frozen=True)
class G(PairExample):
    busy: bool = True
    def _phi(self, alloc):
        phi = super()._phi(alloc)  # [fire sum, pair]
        return np.array([phi[0], phi[1] if self.busy else 0.0, 0.0 if self.busy else phi[1]])
    def _w(self, w):
        return np.array([w[0], w[1] if self.busy else w[2]])
    def loss_augmented(self, w, loss_scale=1.0):
        return super().loss_augmented(self._w(w), loss_scale)
    def predict(self, w):
        return super().predict(self._w(w))

def restricted(paths, w9):
    fixed = list(range(1, 9)); out = []
    for e in examples(paths):
        out.append(G(e.base + (e.features[:, fixed] @ w9[fixed])[None, :], e.features[:, [0]], e.demonstrated, e.R,
                     bool((e.features[:, 0] > 0.5).any())))
    return out

def run(args):
    seed, w = args
    return condg.values(trial_seeds(seed, 100), np.asarray(w, float), np.zeros(5))

if __name__ == "__main__":
    ex = restricted([bundled_path()] + sys.argv[1:], cem.W0)
    print("busy", sum(e.busy for e in ex), "idle", sum(not e.busy for e in ex), flush=True)
    fit = MaxMarginPlanner(iterations=1000, regularization=0.0, step_size=20.0, schedule="constant", loss_scale=float(__import__("os").environ.get("LS", "10")),
                           initial_weights=np.array([0.0, 0.0, 0.0])).fit(ex)
    f, wb, wi = fit.weights_
    print("fire", round(f, 1), "busy pair", round(wb, 1), "idle pair", round(wi, 1), "agree", round(fit.train_agreement_, 3), flush=True)
    w9 = cem.W0.copy(); w9[0] = f
    w20 = np.concatenate([w9, w9, [wb, wi]])
    jobs = [(s, w.tolist()) for s in (29, 7) for w in (np.asarray(cem.W0), w20)]
    with Pool(2) as pool:
        vals = pool.map(run, jobs)
    for i in (1, 3):
        v, ref = vals[i], vals[i - 1]; d = v - ref
        print(jobs[i][0], round(v.mean(), 4), f"{d.mean():+.4f}", (d > 0).sum(), (d < 0).sum(), f"p {wilcoxon(v, ref).pvalue:.2g}", flush=True)
