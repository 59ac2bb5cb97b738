"""Path planners: the task's path from its waypoints or its area."""
