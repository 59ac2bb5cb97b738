"""Smooth hybrid position/force control of a grinding arm (Mohy El Dine et al., ROBIO 2017)."""
