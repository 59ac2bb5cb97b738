# The paper's scenario (Mohy El Dine et al., ROBIO 2017, Section III): every default.
# A flat wall square to the tool 7 cm ahead, 90 N along a 0.6 m path, grinding torque and
# random impacts on. See grinding/scenario/ for every field and its unit.
seed: 0
