"""What MMP learns of the idle spread (w * exp(-d / 20 m) between centroids, while nothing burns) from the
planner's labels, with the fire weight and the busy guards' interaction (the other eight held); then play it."""
import sys, os, numpy as np
from multiprocessing import Pool
import cem
from firesim.demos import ScenePricer, load_demos, bundled_path
from learner.mmp import MaxMarginPlanner
from restricted_gated import G
from spread import values
from scipy.stats import wilcoxon
L = float(os.environ.get("L", "20"))

def examples(paths, w9):
    pricer = ScenePricer(); out = []; fixed = list(range(1, 9))
    for p in paths:
        for d in load_demos(p).demonstrations:
            m = pricer.price(d.scene); model = pricer.model(d.scene.world)
            col = {int(b): j for j, b in enumerate(m.tasks)}
            busy = bool(d.scene.burning.any())
            if busy:
                g = model.geometry.gap[np.ix_(m.tasks, m.tasks)]; intact = ~d.scene.burning[m.tasks]
                R = np.where(g <= 12.0, np.exp(-g / 4.0), 0.0) * intact[:, None] * intact[None, :]
            else:
                c = np.array([b.centroid for b in d.scene.world.buildings])[m.tasks]
                dist = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
                R = np.where(dist <= 3 * L, np.exp(-dist / L), 0.0); np.fill_diagonal(R, 0.0)
            F = m.features.values
            out.append(G(m.base + (F[:, fixed] @ w9[fixed])[None, :], F[:, [0]],
                         np.array([col[int(b)] for b in d.allocation]), R, busy))
    return out

if __name__ == "__main__":
    ex = examples([bundled_path()] + sys.argv[1:], cem.W0)
    print("busy", sum(e.busy for e in ex), "idle", sum(not e.busy for e in ex), flush=True)
    for ls in (10.0, 40.0):
        fit = MaxMarginPlanner(iterations=1000, regularization=0.0, step_size=20.0, schedule="constant", loss_scale=ls,
                               initial_weights=np.zeros(3)).fit(ex)
        f, wb, wi = fit.weights_
        print("margin", ls, "fire", round(f, 1), "busy pair", round(wb, 1), "idle spread", round(wi, 1),
              "agree", round(fit.train_agreement_, 3), flush=True)
        w9 = cem.W0.copy(); w9[0] = f
        jobs = [(s, cem.W0.tolist(), 0.0, 0.0, 0) for s in (29, 7)] + [(s, w9.tolist(), wb, wi, L) for s in (29, 7)]
        with Pool(2) as pool:
            v = pool.map(values, jobs)
        for i, s in enumerate((29, 7)):
            d = v[2 + i] - v[i]
            print(" ", s, round(v[2 + i].mean(), 4), f"{d.mean():+.4f}", (d > 0).sum(), (d < 0).sum(), f"p {wilcoxon(v[2 + i], v[i]).pvalue:.2g}", flush=True)
