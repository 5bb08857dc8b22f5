"""``antagonist equilibrium``: equilibrium activations (11) and linear stability."""

from __future__ import annotations

from antagonist.cli.common import ACTIVATION, ANGLE, EXIT_INFEASIBLE, add_params, emit, number

STABILITY_KEYS = (
    "effective_stiffness",
    "viscosity",
    "viscosity_flexing",
    "viscosity_extending",
    "eigenvalues",
    "eigenvalues_flexing",
    "eigenvalues_extending",
    "natural_frequency",
    "damping_ratio",
    "stable",
)
UNITS = {
    "alpha": "rad",
    "load_force": "N",
    "load_mass": "kg",
    "load_torque": "Nm",
    "gravity_torque": "Nm",
    "muscle_torque": "Nm",
    "stiffness": "Nm/rad",
    "effective_stiffness": "Nm/rad",
    "viscosity": "Nms/rad",
    "viscosity_flexing": "Nms/rad",
    "viscosity_extending": "Nms/rad",
    "eigenvalues": "1/s",
    "eigenvalues_flexing": "1/s",
    "eigenvalues_extending": "1/s",
    "natural_frequency": "rad/s",
    "damping_ratio": "",
}


def add_parser(subparsers):
    p = subparsers.add_parser(
        "equilibrium",
        help="equilibrium activations (11) and linear stability",
        description="Solve the equilibrium (11) at --alpha under a tip load for a2 "
        "(given --a1), a1 (given --a2), or both (given --stiffness), then linearise "
        "the dynamics (7) there. A solution outside [0, 1] is reported infeasible, "
        "not clipped.",
        epilog=f"Exit status: 0 if the equilibrium is feasible; {EXIT_INFEASIBLE} if it is not (the "
        "unclipped solution and the reason are still printed, 'feasible' is false); 2 for a bad argument. "
        "The default --params is calibrated, the preset of the shipped scenarios (it was paper before); "
        "Table 3's activations are those of --params paper.",
    )
    p.add_argument("--alpha", type=ANGLE, required=True, help="equilibrium angle [rad]")
    given = p.add_mutually_exclusive_group(required=True)
    given.add_argument("--a1", type=ACTIVATION, help="extensor activation in [0, 1]; solve a2")
    given.add_argument("--a2", type=ACTIVATION, help="flexor activation in [0, 1]; solve a1")
    given.add_argument(
        "--stiffness", type=number("Nm/rad", gt=0.0), help="wanted joint stiffness [Nm/rad], > 0; solve a1 and a2"
    )
    p.add_argument(
        "--load-force",
        type=number("N"),
        default=0.0,
        help="tip force F_L [N], positive pushes the lever down (default 0)",
    )
    p.add_argument(
        "--load-mass", type=number("kg", ge=0.0), default=0.0, help="point mass at the lever tip [kg], >= 0 (default 0)"
    )
    add_params(p)
    p.set_defaults(run=command)
    return p


def command(args) -> int:
    from antagonist.analysis.stability import linearize
    from antagonist.model.equilibrium import solve_coactivation, solve_equilibrium
    from antagonist.model.presets import preset

    plant = preset(args.params)
    load = {"load_force": args.load_force, "load_mass": args.load_mass}
    if args.stiffness is not None:
        eq = solve_coactivation(plant, args.alpha, args.stiffness, **load)
    else:
        eq = solve_equilibrium(plant, args.alpha, a1=args.a1, a2=args.a2, **load)
    record = {
        "params": args.params,
        "alpha": eq.alpha,
        "a1": eq.a1,
        "a2": eq.a2,
        "feasible": eq.feasible,
        "reason": eq.reason,
        "load_force": eq.load_force,
        "load_mass": eq.load_mass,
        "load_torque": eq.load_torque,
        "gravity_torque": eq.gravity_torque,
        "muscle_torque": eq.muscle_torque,
        "stiffness": eq.stiffness,
    }
    if eq.feasible:
        lin = linearize(plant, eq.alpha, eq.a1, eq.a2, **load)
        record.update({k: getattr(lin, k) for k in STABILITY_KEYS})
    else:
        record.update(dict.fromkeys(STABILITY_KEYS))
    emit(args, record, UNITS, f"Equilibrium ({args.params} parameters)")
    return 0 if eq.feasible else EXIT_INFEASIBLE
