"""DAgger with a composite teacher: the rollout planner (on the student's market) for busy states, the coverage
teacher for idle ones; the student is the six-scene market with a free fire weight and idle spacing (20 m)."""
import sys, os, json, time, numpy as np
from dataclasses import replace
from multiprocessing import Pool
import cem, coverage
from firesim.demos import ScenePricer, save_demos, bundled_path, load_demos
from firesim.environment import SimConfig
from firesim.improvement import PlannerSettings, RolloutPlanner
from firesim.iteration import demonstrations_of
from firesim.simulation import make_simulation
from learner.evaluation import trial_seeds
from learner.mmp import MaxMarginPlanner
from scipy.stats import wilcoxon
from coverage_combo import examples
from spread import Spread, values

def label_job(args):
    index, seed, f, wi = args
    w9 = cem.W0.copy(); w9[0] = f
    student = Spread(w9, 0.0, wi, 20.0)
    planner = RolloutPlanner(None, PlannerSettings(samples=64)); planner._controller = Spread(w9, 0.0, wi, 20.0)
    sim = make_simulation(seed, replace(SimConfig(), ticks=500), policy=student)
    labels, busy, idle = [], 0, 0
    for _ in range(500):
        if sim.tick % 25 == 12:
            burning = sim.burning.any()
            if (burning and busy < 4) or (not burning and idle < 4):
                if burning:
                    busy += 1; alloc = planner.plan(sim.layout, sim.state, 0)
                else:  # a placeholder: the coverage teacher labels idle states when the examples are built
                    idle += 1; alloc = np.flatnonzero(sim.health > 0)[:3]
                labels.append({"tick": sim.tick, "health": sim.health.tolist(), "burning": sim.burning.astype(int).tolist(),
                               "agents": sim.positions.tolist(), "allocation": alloc.tolist()})
        sim.step()
    return {"trial": index, "seed": seed, "labels": labels}

if __name__ == "__main__":
    out = sys.argv[1]; rounds = int(sys.argv[2]); base = int(os.environ.get("LABEL_BASE", "1000"))
    f, wi = 0.0, 0.0; demo_paths = []
    with Pool(2) as pool:
        ref = pool.map(values, [(s, cem.W0.tolist(), 0.0, 0.0, 0) for s in (29, 7)])
        for k in range(1, rounds + 1):
            t0 = time.time()
            rows = pool.map(label_job, [(i, s, f, wi) for i, s in enumerate(trial_seeds(base + k, 12))])
            path = f"{out}_r{k}.yaml"; save_demos(demos_of := demonstrations_of(rows, k), path); demo_paths.append(path)
            ex = examples([bundled_path()] + demo_paths, cem.W0)
            fit = MaxMarginPlanner(iterations=1000, regularization=0.0, step_size=20.0, schedule="constant",
                                   loss_scale=10.0, initial_weights=np.array([f, 0.0, wi])).fit(ex)
            f, _, wi = fit.weights_
            w9 = cem.W0.copy(); w9[0] = f
            v = pool.map(values, [(s, w9.tolist(), 0.0, wi, 20.0) for s in (29, 7)])
            res = []
            for a, r in zip(v, ref):
                d = a - r; res.append(f"{a.mean():.4f} {d.mean():+.4f} {(d > 0).sum()}/{(d < 0).sum()} p {wilcoxon(a, r).pvalue:.2g}")
            print(f"round {k}: {len(demos_of)} labels, fire {f:.1f}, spacing {wi:.1f}, agree {fit.train_agreement_:.3f}; "
                  f"seed 29 {res[0]}; seed 7 {res[1]}; {time.time() - t0:.0f} s", flush=True)
