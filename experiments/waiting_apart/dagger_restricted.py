"""DAgger refining only the fire weight and the guards' interaction (the other eight weights held at the
six-scene policy's): do the labels determine two weights robustly where they scatter ten?"""
import sys, os, json, time, numpy as np
from dataclasses import dataclass
from multiprocessing import Pool
from firesim.demos import save_demos, bundled_path
from firesim.iteration import demonstrations_of
from learner.evaluation import trial_seeds
from learner.mmp import MaxMarginPlanner
from scipy.stats import wilcoxon
import cem
from pairmmp import examples, PairExample
from dagger_pair import label_job, eval_job

FREE = [0]  # fire; the interaction is the last weight and always free

def restrict(ex, w):
    fixed = [j for j in range(9) if j not in FREE]
    return [PairExample(e.base + (e.features[:, fixed] @ w[fixed])[None, :], e.features[:, FREE], e.demonstrated, e.R)
            for e in ex]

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
            ex = restrict(examples([bundled_path()] + demo_paths), w)
            free = np.concatenate([w[FREE], w[9:]])
            fit = MaxMarginPlanner(iterations=1000, regularization=0.0, step_size=20.0, schedule="constant",
                                   loss_scale=10.0, initial_weights=free).fit(ex)
            w = w.copy(); w[FREE] = fit.weights_[:len(FREE)]; w[9] = fit.weights_[-1]
            v29, v7 = pool.map(eval_job, [(29, w), (7, w)])
            res = []
            for v, r in ((v29, ref[0]), (v7, ref[1])):
                d = v - r; res.append(f"{v.mean():.4f} {d.mean():+.4f} {(d > 0).sum()}/{(d < 0).sum()} p {wilcoxon(v, r).pvalue:.2g}")
            print(f"round {k}: {len(demos_of)} labels, {len(ex)} examples, agree {fit.train_agreement_:.3f}, w {np.round(w, 1).tolist()}; "
                  f"seed 29 {res[0]}; seed 7 {res[1]}; {time.time() - t0:.0f} s", flush=True)
            json.dump(w.tolist(), open(f"{out}_r{k}.json", "w"))
