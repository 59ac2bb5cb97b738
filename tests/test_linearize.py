"""grinding.analysis.linearize on blocks with a closed form: the wrist admittance alone and the
position loop on a point mass, against A and B worked out by hand."""

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, MatrixGain

from rigs import with_arm_model

from grinding.analysis.linearize import linearize
from grinding.model.robot import TCP_FRAME, TOOL_BODY, make_arm_model
from grinding.systems.paper.position_loop import PositionLoop
from grinding.model.gains import admittance_gains
from grinding.systems.paper.wrist_admittance import WristAdmittance

H = 1e-3  # s, the control period


def _critical_zoh(omega, M, h):
    """(Phi, Gamma) of M q'' + 2 M omega q' + M omega^2 q = u held over h, by hand:
    e^{At} = e^{-omega t} [[1 + omega t, t], [-omega^2 t, 1 - omega t]], and
    Gamma = (1/M) int_0^h e^{At} [0; 1] dt = (1/M) [(1 - e^{-wh}(1 + wh)) / w^2, h e^{-wh}]."""
    e = math.exp(-omega * h)
    Phi = e * np.array([[1 + omega * h, h], [-omega**2 * h, 1 - omega * h]])
    Gamma = np.array([(1 - e * (1 + omega * h)) / omega**2, h * e]) / M
    return Phi, Gamma


def test_wrist_admittance_alone_matches_its_zero_order_hold_by_hand():
    # The paper's admittance: omega_i = 7 rad/s, critically damped, K_i = 20 N m/rad.
    omega, K_i = 7.0, 20.0
    M_i, D_i, K = admittance_gains(omega, 1.0, K_i / omega**2)
    T_axle = 0.2  # s, the axle torque's low-pass (WristAdmittance's default)
    block = WristAdmittance(make_arm_model(), M_i=M_i, D_i=D_i, K_i=K, K_p=1e4, K_d=200.0,
                            control_period_s=H, axle_torque_time_constant_s=T_axle)
    diagram = with_arm_model(block)  # the encoders' measured_state through the ArmModel
    context = diagram.CreateDefaultContext()
    for name, size in (("measured_state", 12), ("wrench", 6), ("q_cmd", 3)):
        diagram.GetInputPort(name).FixValue(context, np.zeros(size))
    lin = linearize(diagram, context, H, inputs=("wrench",))

    # (q_ref 4-6, qdot_ref 4-6) of eqs. (16)-(17): the admittance's groups 0 and 1
    rows = [next(i for i, e in enumerate(lin.states)
                 if e.system == "block" and e.group == k // 3 and e.index == k % 3)
            for k in range(6)]
    A, B = lin.A[np.ix_(rows, rows)], lin.B[rows]
    Phi, Gamma = _critical_zoh(omega, M_i, H)
    # At q = 0 the disc axle is joint 4's axis and the sensor's y and z are joints 5 and
    # 6's, so a torque about x_S, y_S, z_S is tau_ext of joints 4, 5, 6 (eq. 15, K_reac = 1);
    # joint 4 yields only to what its low-pass has not yet taken: 1 - lag, lag = 1 - e^{-h/T}.
    yields = [math.exp(-H / T_axle), 1.0, 1.0]
    for j in range(3):
        pair = [j, 3 + j]
        np.testing.assert_allclose(A[np.ix_(pair, pair)], Phi, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(B[pair, j], yields[j] * Gamma, rtol=1e-5, atol=1e-12)
        others = [k for k in range(6) if k not in pair]
        np.testing.assert_allclose(A[np.ix_(pair, others)], 0.0, atol=1e-9)
    # A force at So has a moment about the disc centre, m = -p x f with p = (p_x, 0, 0)
    # from So to it (read from the model): f_z pitches joint 5 by p_x, f_y yaws 6 by -p_x.
    model = make_arm_model()
    p = model.GetFrameByName(TCP_FRAME).CalcPose(
        model.CreateDefaultContext(), model.GetBodyByName(TOOL_BODY).body_frame()).translation()
    np.testing.assert_allclose(p[1:], 0.0, atol=1e-12)
    expected = np.zeros((6, 3))
    expected[[1, 4], 2] = p[0] * Gamma
    expected[[2, 5], 1] = -p[0] * Gamma
    np.testing.assert_allclose(B[:, 3:], expected, rtol=1e-5, atol=1e-12)


def _point_mass(h, mass):
    """A discrete MultibodyPlant (sampled output ports, Drake's default): a point mass on
    three prismatic joints x, y, z (two massless sliders; translation only, so a ball of
    that mass), actuated, no gravity."""
    plant = MultibodyPlant(h)
    parent = plant.world_body()
    for axis, name in zip(np.eye(3), "xyz"):
        inertia = (SpatialInertia.SolidSphereWithMass(mass, 0.05) if name == "z"
                   else SpatialInertia.Zero())
        body = plant.AddRigidBody(f"slider_{name}", inertia)
        joint = plant.AddJoint(PrismaticJoint(f"{name}", parent.body_frame(),
                                              body.body_frame(), axis))
        plant.AddJointActuator(f"{name}_motor", joint)
        parent = body
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    plant.Finalize()
    return plant


def test_position_loop_on_a_point_mass_matches_symplectic_euler_by_hand():
    mass, K_P, K_D = 2.0, 900.0, 60.0  # kg, 1/s^2, 1/s (30 rad/s, critically damped)
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", _point_mass(H, mass))
    loop = builder.AddNamedSystem("position_loop", PositionLoop(K_P, K_D))
    split = builder.AddSystem(Demultiplexer([3, 3]))
    force = builder.AddSystem(MatrixGain(mass * np.eye(3)))  # F = m alpha_v (eq. 1, S_v = I)
    builder.Connect(plant.get_state_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), loop.GetInputPort("p_measured"))
    builder.Connect(split.get_output_port(1), loop.GetInputPort("v_measured"))
    builder.Connect(loop.GetOutputPort("alpha_v"), force.get_input_port())
    builder.Connect(force.get_output_port(), plant.get_actuation_input_port())
    for name in ("r_d", "dr_d", "ddr_d"):
        builder.ExportInput(loop.GetInputPort(name), name)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    for name in ("r_d", "dr_d", "ddr_d"):
        diagram.GetInputPort(name).FixValue(context, np.zeros(3))
    lin = linearize(diagram, context, H, inputs=("r_d", "dr_d", "ddr_d"))

    # Drake's discrete step without contact: v+ = v + h a, q+ = q + h v+, with eq. (8)
    # a = ddr + K_D (dr - v) + K_P (r - q). Per axis, state (q, v):
    A = np.array([[1 - H**2 * K_P, H * (1 - H * K_D)], [-H * K_P, 1 - H * K_D]])
    B = np.array([[H**2 * K_P, H**2 * K_D, H**2], [H * K_P, H * K_D, H]])
    assert [e.meaning for e in lin.states] == ["x_x", "y_x", "z_x", "x_v", "y_v", "z_v"]
    I3 = np.eye(3)
    np.testing.assert_allclose(lin.A, np.kron(A, I3), rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(lin.B, np.kron(B, I3), rtol=1e-7, atol=1e-12)
    # Its eigenvalues: z^2 - (2 - h^2 K_P - h K_D) z + (1 - h K_D) = 0, real (the discrete
    # loop is slightly overdamped), 0.97478 and 0.96432: stable.
    trace, det = 2 - H**2 * K_P - H * K_D, 1 - H * K_D
    roots = (trace + np.array([1, -1]) * math.sqrt(trace**2 - 4 * det)) / 2
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(lin.A).real), np.repeat(roots[::-1], 3),
                               rtol=1e-7)
