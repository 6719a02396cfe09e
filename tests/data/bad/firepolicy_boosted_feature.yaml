version: 1
domain: firesim
model: boosted
features: [fire, health]
trees:
  - {feature: [7, -1, -1], threshold: [0.5, 0, 0], left: [1, -1, -1], right: [2, -1, -1], value: [0, 1, -1]}
