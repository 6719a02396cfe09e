"""The planner's busy labels (fire weight) + the coverage teacher's idle labels (spacing), two free weights."""
import sys, numpy as np
from multiprocessing import Pool
import cem
from firesim.demos import ScenePricer, load_demos, bundled_path
from learner.mmp import MaxMarginPlanner
from restricted_gated import G
from spread import values
from scipy.stats import wilcoxon
import coverage

def examples(paths, w9):
    pricer = ScenePricer(); out = []; fixed = list(range(1, 9))
    for p in paths:
        for d in load_demos(p).demonstrations:
            m = pricer.price(d.scene); F = m.features.values
            col = {int(b): j for j, b in enumerate(m.tasks)}
            n = len(m.tasks)
            if d.scene.burning.any():
                alloc, R, busy = np.array([col[int(b)] for b in d.allocation]), np.zeros((n, n)), True
            else:
                alloc, dist = coverage.coverage_label(m, d.scene)
                R = np.where(dist <= 60, np.exp(-dist / 20.0), 0.0); np.fill_diagonal(R, 0.0); busy = False
            out.append(G(m.base + (F[:, fixed] @ w9[fixed])[None, :], F[:, [0]], alloc, R, busy))
    return out

if __name__ == "__main__":
    ex = examples([bundled_path()] + sys.argv[1:], cem.W0)
    fit = MaxMarginPlanner(iterations=1000, regularization=0.0, step_size=20.0, schedule="constant", loss_scale=10.0,
                           initial_weights=np.zeros(3)).fit(ex)
    f, _, wi = fit.weights_
    print("fire", round(f, 1), "idle spacing", round(wi, 1), "agree", round(fit.train_agreement_, 3), flush=True)
    w9 = cem.W0.copy(); w9[0] = f
    seeds = (29, 7, 13)
    jobs = [(s, cem.W0.tolist(), 0.0, 0.0, 0) for s in seeds] + [(s, w9.tolist(), 0.0, wi, 20.0) for s in seeds]
    with Pool(2) as pool:
        v = pool.map(values, jobs)
    for i, s in enumerate(seeds):
        d = v[3 + i] - v[i]
        print(" ", s, round(v[3 + i].mean(), 4), f"{d.mean():+.4f}", (d > 0).sum(), (d < 0).sum(), f"p {wilcoxon(v[3 + i], v[i]).pvalue:.2g}", flush=True)
