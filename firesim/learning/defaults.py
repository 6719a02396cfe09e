"""The fire domain's MMP settings, apart from the training code so that the command line
reads its defaults without importing the learner."""

# Profits are in seconds and features about 0..1, so the bias must reach tens of seconds to
# change a choice; a constant step of 10 s gets there.
TRAINING = {"regularization": 0.001, "step_size": 10.0, "schedule": "constant", "loss_scale": 10.0}
