"""The tiny configuration the shared fixtures use."""

#: A tiny but complete configuration: every phase runs in a second or two.
TINY_OVERRIDES = [
    "exploration.steps=500",
    "som.rows=8",
    "som.cols=8",
    "som.epochs=10",
    "som.learning_rate_step=0.1",
    "som.radius_start=4",
    "rbf.hidden_forward=12",
    "rbf.hidden_backward=12",
    "rbf.hidden_left=10",
    "rbf.hidden_right=10",
    "rbf.max_iterations=150",
    "experiment.tasks=2",
    "experiment.runs=2",
    "experiment.time_limit_s=40",
]
