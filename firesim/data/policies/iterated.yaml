version: 1
domain: firesim
features:
- fire
- size
- health
- closest_task
- closest_agent
- blurred_size
- blurred_health
- constant
- threatened_value
weights:
- -955.5988710635874
- 10.259623938430531
- 20.652108507917884
- 0.2608796047099317
- -24.15712828632061
- 0.23548849213703418
- 21.24078571745769
- 0.0
- 21.24078591762248
interactions:
  waiting_apart: -159.88765948125808
training:
  regularization: 0.0
  step_size: 20.0
  schedule: constant
  loss_scale: 10.0
  iterations: 1000
  examples: 293
  teach: choice
  round: 3
  refined:
  - fire
  - waiting_apart
  train_agreement: 0.8018
