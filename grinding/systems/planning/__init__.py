"""The blocks that plan the path on the surface as seen and keep the plan's clock, one
LeafSystem per module."""
