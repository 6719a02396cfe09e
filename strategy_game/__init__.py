"""The adversarial strategy game (DESIGN §5): teams allocate agents to offense and defense."""
