"""What both domains and the learner share that is not learning: reading and validating user
files (`plumbing.inputs`), atomic writes and strict JSON, progress bars (`plumbing.progress`),
plots (`plumbing.plots`) and command-line plumbing (`plumbing.commands`)."""
