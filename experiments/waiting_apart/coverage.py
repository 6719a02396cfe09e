"""A teacher of waiting positions that values coverage of the next ignition: while nothing burns, the three
buildings (one a responder) that minimise the value-weighted distance from every intact building to its
nearest responder, plus the travel to them. What spacing weight does MMP learn from its labels?"""
import sys, itertools, numpy as np
from multiprocessing import Pool
import cem
from firesim.demos import ScenePricer, load_demos, bundled_path
from learner.mmp import MaxMarginPlanner
from restricted_gated import G
from spread import values
from scipy.stats import wilcoxon
from scipy.optimize import linear_sum_assignment
L = 20.0
TRAVEL = float(__import__("os").environ.get("TRAVEL", "1.0"))  # weight of the travel term

def coverage_label(m, scene):
    c = np.array([b.centroid for b in scene.world.buildings])[m.tasks]
    size = np.array([b.area for b in scene.world.buildings])[m.tasks]
    value = size * scene.health[m.tasks]
    dist = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
    n_agents, n = m.base.shape
    travel = -m.base  # idle: profit = -travel time
    best, pick = np.inf, None
    for combo in itertools.combinations(range(n), n_agents):
        cover = (value * dist[list(combo)].min(axis=0)).sum() / value.sum()
        rows, cols = linear_sum_assignment(travel[:, list(combo)])
        cost = cover + TRAVEL * travel[rows, np.array(combo)[cols]].sum() / n_agents / 10.0
        if cost < best:
            best, alloc = cost, np.empty(n_agents, int)
            alloc[rows] = np.array(combo)[cols]; pick = alloc
    return pick, dist

def examples(paths, w9):
    pricer = ScenePricer(); out = []; fixed = list(range(1, 9)); changed = 0
    for p in paths:
        for d in load_demos(p).demonstrations:
            if d.scene.burning.any():
                continue
            m = pricer.price(d.scene)
            alloc, dist = coverage_label(m, d.scene)
            R = np.where(dist <= 3 * L, np.exp(-dist / L), 0.0); np.fill_diagonal(R, 0.0)
            F = m.features.values
            out.append(G(m.base + (F[:, fixed] @ w9[fixed])[None, :], F[:, [0]], alloc, R, False))
    return out

if __name__ == "__main__":
    ex = examples(sys.argv[1:], cem.W0)
    print("idle labels", len(ex), flush=True)
    fit = MaxMarginPlanner(iterations=1000, regularization=0.0, step_size=20.0, schedule="constant", loss_scale=10.0,
                           initial_weights=np.zeros(3)).fit(ex)
    wi = fit.weights_[2]
    print("travel", TRAVEL, "idle spacing", round(wi, 1), "agree", round(fit.train_agreement_, 3), flush=True)
    jobs = [(s, cem.W0.tolist(), 0.0, 0.0, 0) for s in (29, 7)] + [(s, cem.W0.tolist(), 0.0, wi, L) for s in (29, 7)]
    with Pool(2) as pool:
        v = pool.map(values, jobs)
    for i, s in enumerate((29, 7)):
        d = v[2 + i] - v[i]
        print(" ", s, round(v[2 + i].mean(), 4), f"{d.mean():+.4f}", (d > 0).sum(), (d < 0).sum(), f"p {wilcoxon(v[2 + i], v[i]).pvalue:.2g}", flush=True)
