version: 1
domain: firesim
model: boosted
features: [fire, health]
weights: [1.0, .nan]
trees: []
