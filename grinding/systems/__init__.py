"""The controller's blocks: the paper's (paper/), the estimators (estimation/), the safety
layer (safety/)."""
