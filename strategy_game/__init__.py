"""The adversarial strategy game (DESIGN §5): teams allocate agents to offense and defense.

Built so far: rules (vectorised headless resolution and exact expected scores), the blitz and
sneaky opponents plus MODULE:NAME opponents, and the best-response expert.
"""
