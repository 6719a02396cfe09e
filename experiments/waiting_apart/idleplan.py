"""Does a planner that plans while nothing burns (holding its candidate until something ignites) spread the responders?"""
import sys, numpy as np
from multiprocessing import Pool
from dataclasses import replace
from firesim import environment
from firesim.improvement import RolloutPlanner, PlannerSettings
from firesim.simulation import make_simulation
from firesim.environment import SimConfig
from firesim.named_policies import resolve_policy
from learner.evaluation import trial_seeds
from firesim.improvement import _Futures

class IdlePlanner(RolloutPlanner):
    def evaluate(self, layout, state, episode, candidates):
        settings, model = self.settings, layout.model(episode)
        n_c, samples = len(candidates), settings.samples
        key = (id(model), n_c * samples)
        if key not in self._futures:
            self._futures[key] = _Futures(model, n_c * samples)
        fut = self._futures[key]
        seeds = [s.generate_state(2) for s in self._seeds.spawn(samples)]
        branch = fut.branch(layout, state, episode, [seeds[k // n_c] for k in range(fut.size)])
        held = np.tile(candidates, (samples, 1))
        holding = np.tile(np.arange(n_c) > 0, samples)
        everyone = np.arange(fut.size)
        for t in range(settings.horizon):
            targets = self._controller.decide(fut.layout, branch, everyone)
            targets[holding] = held[holding]
            branch = environment.step(fut.layout, branch, targets)
            holding &= ~branch.burning.reshape(fut.size, -1).any(axis=1)
        health = branch.health.reshape(fut.size, -1); still = branch.burning.reshape(fut.size, -1)
        kept = (health * model.sizes * np.where(still, 0.0, 1.0)).sum(axis=1)
        return kept.reshape(samples, n_c).mean(axis=0)
    def plan(self, layout, state, episode):
        base = self._controller.decide(layout, state, [episode])[0]
        self.last_base = base
        cands = self.candidates(layout, episode, base)
        vals = self.evaluate(layout, state, episode, cands)
        return cands, vals

SW = 4
def job(seed):
    policy = resolve_policy(sys.argv[1])
    pl = IdlePlanner(policy, PlannerSettings(samples=32, swaps=SW))
    sim = make_simulation(seed, replace(SimConfig(), ticks=500), policy=policy)
    geo = sim.layout.model(0).geometry
    out = []
    for _ in range(500):
        if sim.tick % 25 == 12 and not sim.burning.any() and len(out) < 3:
            cands, vals = pl.plan(sim.layout, sim.state, 0)
            def pair(c):
                s = [b for b in c if b >= 0]
                g = geo.gap[np.ix_(s, s)]
                return 0.5 * np.where(g <= 12, np.exp(-g / 4), 0).sum()
            pv = np.array([pair(c) for c in cands])
            out.append((sim.tick, pv.tolist(), (vals - vals[0]).tolist()))
        sim.step()
    return out

if __name__ == "__main__":
    seeds = trial_seeds(5, 8)
    with Pool(2) as pool:
        res = pool.map(job, seeds)
    n = dev = spread = join = 0
    for r in res:
        for tick, pv, gains in r:
            pv, gains = np.array(pv), np.array(gains); n += 1
            b = int(np.argmax(gains))
            print(tick, "pair base", round(pv[0], 2), "cands", np.round(pv[1:], 2).tolist(), "gains", np.round(gains[1:], 1).tolist())
            if gains[b] >= 5:
                dev += 1; spread += pv[b] < pv[0] - 0.05; join += pv[b] > pv[0] + 0.05
    print(f"idle states {n}, deviations {dev}, to spread {spread}, to join {join}")
