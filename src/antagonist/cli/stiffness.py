"""``antagonist stiffness``: net torque, stiffness (9) and viscosity at one state."""

from __future__ import annotations

from antagonist.cli.common import ACTIVATION, ANGLE, add_params, emit, number

UNITS = {
    "alpha": "rad",
    "omega": "rad/s",
    "torque": "Nm",
    "force_extensor": "N",
    "force_flexor": "N",
    "stiffness": "Nm/rad",
    "viscosity": "Nms/rad",
    "viscosity_flexing": "Nms/rad",
    "viscosity_extending": "Nms/rad",
}


def add_parser(subparsers):
    p = subparsers.add_parser(
        "stiffness",
        help="net torque, stiffness (9) and viscosity at one state",
        description="Net muscle torque [Nm], joint stiffness K (9) [Nm/rad] and "
        "viscosity B [Nms/rad] at one state. At omega = 0, B jumps: both one-sided "
        "values are given (viscosity_flexing: omega -> 0+, viscosity_extending: "
        "omega -> 0-) and 'viscosity' is null.",
        epilog="The default --params is calibrated, the preset of the shipped scenarios (it was paper before).",
    )
    p.add_argument("--alpha", type=ANGLE, required=True, help="joint angle [rad], 0 = horizontal")
    p.add_argument("--omega", type=number("rad/s"), default=0.0, help="angular velocity [rad/s] (default 0)")
    p.add_argument("--a1", type=ACTIVATION, required=True, help="extensor (M1) activation in [0, 1]")
    p.add_argument("--a2", type=ACTIVATION, required=True, help="flexor (M2) activation in [0, 1]")
    add_params(p)
    p.set_defaults(run=command)
    return p


def command(args) -> int:
    from antagonist.model.joint import joint_stiffness, joint_viscosity, muscle_forces, net_torque
    from antagonist.model.presets import preset

    plant = preset(args.params)
    state = (args.alpha, args.omega, args.a1, args.a2)
    f1, f2 = muscle_forces(plant, *state)
    b_plus = joint_viscosity(plant, *state, side=1.0)
    b_minus = joint_viscosity(plant, *state, side=-1.0)
    record = {
        "params": args.params,
        "alpha": args.alpha,
        "omega": args.omega,
        "a1": args.a1,
        "a2": args.a2,
        "torque": net_torque(plant, *state),
        "force_extensor": f1,
        "force_flexor": f2,
        "stiffness": joint_stiffness(plant, *state),
        "viscosity": b_plus if args.omega != 0 else None,
        "viscosity_flexing": b_plus,
        "viscosity_extending": b_minus,
    }
    emit(args, record, UNITS, f"Joint state ({args.params} parameters)")
    return 0
