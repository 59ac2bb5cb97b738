"""The safety layer: limits, the supervisor and the safe stops, one LeafSystem per module."""
