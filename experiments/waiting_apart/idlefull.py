"""The full planner with and without planning while nothing burns, 10 paired episodes against each other."""
import sys, numpy as np
from multiprocessing import Pool
from dataclasses import replace
from firesim.improvement import RolloutPlanner, PlannerSettings
from firesim.simulation import make_simulation
from firesim.environment import SimConfig
from firesim.named_policies import resolve_policy
from firesim import environment
from learner.evaluation import trial_seeds
from idleplan import IdlePlanner

class FullIdle(RolloutPlanner):
    def plan(self, layout, state, episode):
        if state.burning[layout.buildings(episode)].any():
            return super().plan(layout, state, episode)
        base = self._controller.decide(layout, state, [episode])[0]
        self.last_base, self.last_candidates, self.last_values = base, None, None
        busy_settings = self.settings
        self.settings = replace(busy_settings, swaps=4)
        cands = self.candidates(layout, episode, base)
        self.settings = busy_settings
        if len(cands) == 1:
            return base
        vals = IdlePlanner.evaluate(self, layout, state, episode, cands)
        gains = vals - vals[0]; b = int(np.argmax(gains))
        return cands[b] if gains[b] >= self.settings.min_gain else base

def job(args):
    seed, idle = args
    policy = resolve_policy(sys.argv[1])
    settings = PlannerSettings(samples=32)
    pl = (FullIdle if idle else RolloutPlanner)(policy, settings)
    sim = make_simulation(seed, replace(SimConfig(), ticks=500), policy=pl)
    for _ in range(500):
        sim.step()
    return environment.value_remaining(sim.layout, sim.state, 0)

if __name__ == "__main__":
    seeds = trial_seeds(int(sys.argv[2]), int(sys.argv[3]))
    with Pool(2) as pool:
        a = np.array(pool.map(job, [(s, False) for s in seeds]))
        b = np.array(pool.map(job, [(s, True) for s in seeds]))
    d = b - a
    print("planner", a.round(3).tolist(), a.mean()); print("idle planner", b.round(3).tolist(), b.mean())
    print("diff", d.mean(), (d > 0).sum(), (d < 0).sum())
