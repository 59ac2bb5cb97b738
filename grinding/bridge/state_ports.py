"""A discrete state in named parts, each part an output port with no Python callback."""

import numpy as np


class StateParts:
    """Declares on ``system`` one discrete state group per part of ``parts`` ((name,
    initial values), ...) and, for each part not ``hidden``, an output port of its name that
    copies its group (``DeclareStateOutputPort``: C++, no callback a cycle). ``read`` and
    ``write`` see the parts as one vector, in order: an update works on it as on a single
    state vector; ``offsets[name]`` is where a part starts in it."""

    def __init__(self, system, parts, hidden=()):
        self._groups = [system.DeclareDiscreteState(np.atleast_1d(np.asarray(value, float)))
                        for _, value in parts]
        sizes = [np.atleast_1d(value).size for _, value in parts]
        bounds = np.cumsum([0] + sizes)
        self.offsets = {name: int(start) for (name, _), start in zip(parts, bounds[:-1])}
        self._bounds = list(zip(bounds[:-1], bounds[1:]))
        for (name, _), group in zip(parts, self._groups):
            if name not in hidden:
                system.DeclareStateOutputPort(name, group)

    def read(self, context) -> np.ndarray:
        """The parts' values, concatenated (a copy)."""
        return np.concatenate([context.get_discrete_state(group).get_value()
                               for group in self._groups])

    def write(self, discrete_state, x) -> None:
        """Sets the parts to the entries of ``x`` (``read``'s layout); ``discrete_state``: a
        DiscreteValues (a State's ``get_mutable_discrete_state()``)."""
        for group, (start, stop) in zip(self._groups, self._bounds):
            discrete_state.get_mutable_vector(group).SetFromVector(x[start:stop])
