"""The estimators between the sensors and the control law, one LeafSystem per module."""
