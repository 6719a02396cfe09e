import sys, json, time
import numpy as np
from multiprocessing import Pool
import harness as h
from learner.evaluation import trial_seeds
from learner import LinearPolicy
from firesim.features import FEATURE_NAMES

TRAIN = trial_seeds(1000, 200)
free = [i for i, n in enumerate(FEATURE_NAMES) if n != "constant"]
W0 = LinearPolicy.load('/tmp/learned.yaml', 'firesim', FEATURE_NAMES).weights

def evaluate(theta):
    w9 = np.zeros(9); w9[free] = theta[:8]
    return h.values(TRAIN, w9, theta[8:]).mean()

if __name__ == "__main__":
    use_extra = sys.argv[1] == "extra"
    rng = np.random.default_rng(int(sys.argv[2]))
    mean = np.concatenate([W0[free], np.zeros(3)])
    std = np.array([300, 20, 20, 20, 20, 20, 20, 20] + ([300, 300, 200] if use_extra else [0, 0, 0]), float)
    with Pool(2) as pool:
        base = pool.map(evaluate, [mean, mean])[0]
        print("base", base, flush=True)
        best = (base, mean)
        for gen in range(12):
            pop = mean + std * rng.standard_normal((24, mean.size))
            pop[0] = mean
            scores = np.array(pool.map(evaluate, list(pop)))
            elite = pop[np.argsort(-scores)[:6]]
            if scores.max() > best[0]:
                best = (scores.max(), pop[np.argmax(scores)])
            mean = elite.mean(axis=0)
            std = 0.7 * std + 0.3 * elite.std(axis=0)
            print(gen, round(scores[0], 4), round(scores.max(), 4), np.round(mean, 1).tolist(), flush=True)
        json.dump({"best": best[0], "theta": best[1].tolist(), "mean": mean.tolist()}, open(f"cem_{sys.argv[1]}_{sys.argv[2]}.json", "w"))
