"""Market-based task allocation: sequential single-item auctions and an optimal baseline.

The market knows nothing of any domain: it sees a profit matrix (agents x tasks) and
returns who does what. A profit of -inf marks a pair that must never be awarded.
"""

from market.assignment import UNASSIGNED, Assignment
from market.auction import interacting_auction, sequential_auction
from market.optimal import optimal_assignment
from plumbing.compiled_cache import keep_true_once

keep_true_once()  # numba's cached kernels dropped if their sources changed, before any is loaded

__all__ = ["UNASSIGNED", "Assignment", "interacting_auction", "optimal_assignment", "sequential_auction"]
