"""Learning the market's bias from demonstrated allocations (Maximum Margin Planning).

Domain-agnostic: it sees a domain only through training examples (DESIGN §3.1).
"""
