"""A user's own block in the paper's diagram: build_controller(replace={name: system}),
the replacement's ports checked against the block it replaces."""

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import PassThrough

from grinding.diagram import build_controller, check_replacement
from grinding.scenario import Scenario
from grinding.simulate import simulate
from grinding.systems.paper.force_loop import ForceLoop
from grinding.systems.estimation.wrench_filter import WrenchFilter


class ConstantForce(LeafSystem):
    """The force loop's ports (inputs normal_force_measured, normal_force_reading, s_f,
    wall_seen, cop_offset, f_task; outputs f_cmd, f_d, t_impact, force_error_integral),
    commanding ``force`` N from the first update on: no feedback at all."""

    def __init__(self, force, inputs=("normal_force_measured", "normal_force_reading",
                                      "s_f", "wall_seen", "cop_offset", "f_task"),
                 f_cmd_size=1):
        super().__init__()
        for name in inputs:
            self.DeclareVectorInputPort(name, 1)
        self.DeclareVectorOutputPort("f_cmd", f_cmd_size,
                                     lambda c, out: out.SetFromVector([force] * f_cmd_size))
        for name, value in (("f_d", force), ("t_impact", np.nan),
                            ("force_error_integral", 0.0)):
            self.DeclareVectorOutputPort(
                name, 1, lambda c, out, value=value: out.SetFromVector([value]))


def _subsystem(diagram, name):
    return diagram.GetSubsystemByName(name)


def test_the_replacement_is_wired_in_the_blocks_place():
    mine = ForceLoop(f_final=50.0, ramp_duration_s=0.5, K_PF=0.3)
    controller = build_controller(Scenario(), replace={"force_control_loop": mine})
    assert _subsystem(controller, "force_control_loop") is mine
    # the wrist admittance and the rest are the paper's
    assert type(_subsystem(controller, "wrist_admittance")).__name__ == "WristAdmittance"


def test_a_replacement_runs_in_the_closed_loop():
    # 3 N commanded from the start (in free space S_f = 0 and the hybrid law applies none
    # of it): the diagram runs with the user's block, and the logged force loop's signals
    # are the replacement's.
    run = simulate(Scenario(), end_time=0.3,
                   replace={"force_control_loop": ConstantForce(3.0)})
    assert run.failure is None
    np.testing.assert_array_equal(run.logs["f_cmd"][:, 0], 3.0)
    np.testing.assert_array_equal(run.logs["f_d"][:, 0], 3.0)


@pytest.mark.parametrize("replacement, words", [
    (ConstantForce(1.0, inputs=("normal_force_measured", "normal_force_reading", "s_f",
                                "cop_offset", "f_task")),
     ["replace['force_control_loop']", "no input port 'wall_seen'", "a vector of 1"]),
    (ConstantForce(1.0, f_cmd_size=2),
     ["replace['force_control_loop']", "output port 'f_cmd' is a vector of 2",
      "force_control_loop's is a vector of 1"]),
    (ConstantForce(1.0, inputs=("normal_force_measured", "normal_force_reading", "s_f",
                                "wall_seen", "cop_offset", "f_task", "extra")),
     ["input port 'extra' is not one of force_control_loop's", "unconnected"]),
    ("a force law", ["replace['force_control_loop']", "expected a pydrake System", "str"]),
])
def test_a_replacement_with_other_ports_is_refused_naming_the_port(replacement, words):
    with pytest.raises(ValueError) as error:
        build_controller(Scenario(), replace={"force_control_loop": replacement})
    assert "\n" not in str(error.value)
    for word in words:
        assert word in str(error.value), str(error.value)


def test_an_unknown_block_is_named():
    with pytest.raises(ValueError, match="no block named 'force_loop'.*force_control_loop"):
        build_controller(Scenario(), replace={"force_loop": ConstantForce(1.0)})


def test_ports_are_compared_by_name_kind_and_size():
    block = WrenchFilter(50.0, 1e-3)  # wrench (6) -> wrench_filtered (6)
    check_replacement("wrench_filter", block, WrenchFilter(20.0, 1e-3))
    with pytest.raises(ValueError, match="no input port 'wrench'"):
        check_replacement("wrench_filter", block, PassThrough(6))
    only_input = LeafSystem()
    only_input.DeclareVectorInputPort("wrench", 6)
    with pytest.raises(ValueError, match="no output port 'wrench_filtered'"):
        check_replacement("wrench_filter", block, only_input)
