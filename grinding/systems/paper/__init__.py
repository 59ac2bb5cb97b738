"""The blocks of the paper's Fig. 2 and Fig. 3, one LeafSystem per module."""
