"""`pamarm arm pose|statics|inverse|workspace|plot`: the arm's kinematics, statics and workspace.

Quantities may carry units ('27cm', '300kPa', '250g', '30deg'); pressures are gauge.
Every command prints text, or JSON with --json; bad input exits with status 2.
numpy and the arm's models are imported by the command that runs, not when the parser is
built, so that `pamarm --help` answers at once.
"""

from ..errors import InputError
from ..units import parse_quantity

P_UNIT = 1e3


def _quantities(text, dimension, field, count=None):
    """Comma-separated quantities ('1cm,0,-2mm') to SI floats, optionally exactly count of them."""
    import numpy as np

    items = [item for item in str(text).split(",")]
    if count is not None and len(items) != count:
        raise InputError(field, text, f"{count} comma-separated values")
    return np.array([parse_quantity(item, dimension, f"{field}[{k}]")
                     for k, item in enumerate(items)])


def _description(args):
    """Arm description from --arm FILE or the seed's default with --sections N."""
    from .description import default_arm, load_arm
    description = load_arm(args.arm) if args.arm else default_arm(args.sections)
    if args.no_ossicles:
        from .experiments import with_ossicles
        description = with_ossicles(description, False)
    return description


def _model(description):
    from .dynamics import ArmModel
    return ArmModel(description, buckling=True)


def _payload(args, description):
    if args.payload is None:
        return description.payload_mass
    mass = parse_quantity(args.payload, "mass", "payload")
    if mass < 0.0:
        raise InputError("payload", args.payload, "a mass >= 0")
    return mass


def pose_report(description, q) -> dict:
    """Per section h, theta, phi, the end points and the parameters used (r, h0, PAM angles)."""
    import numpy as np

    from .description import PAMS_PER_SECTION
    from .kinematics import chain, section_shape
    q = np.asarray(q, dtype=float)
    sections = []
    for i, (section, pose) in enumerate(zip(description.sections, chain(description, q))):
        pams = q[PAMS_PER_SECTION * i:PAMS_PER_SECTION * (i + 1)]
        dh, theta, phi = section_shape(pams, section.radius, section.pam_angles)
        sections.append({
            "section": i + 1,
            "h_m": float(section.rest_length + dh),
            "theta_deg": float(np.degrees(theta)),
            "phi_deg": float(np.degrees(phi)) if theta > 0.0 else 0.0,
            "pam_length_changes_m": pams.tolist(),
            "bend_end_m": np.asarray(pose.bend_end).ravel().tolist(),
            "end_m": np.asarray(pose.end).ravel().tolist(),
            "parameters": {"r_m": section.radius, "h0_m": section.rest_length,
                           "pam_angles_deg": np.degrees(section.pam_angles).tolist(),
                           "divider_length_m": section.divider_length,
                           "ossicles": section.ossicles},
        })
    return {"sections": sections, "tip_m": sections[-1]["end_m"]}


def _pose_text(report) -> str:
    lines = []
    for s in report["sections"]:
        end = ", ".join(f"{v * 100:.2f}" for v in s["end_m"])
        lines.append(f"section {s['section']}: h = {s['h_m'] * 100:.2f} cm, theta = "
                     f"{s['theta_deg']:.2f} deg, phi = {s['phi_deg']:.2f} deg, end = ({end}) cm "
                     f"[r = {s['parameters']['r_m'] * 100:g} cm, h0 = "
                     f"{s['parameters']['h0_m'] * 100:g} cm]")
    return "\n".join(lines)


def _solution_report(description, solution) -> dict:
    report = pose_report(description, solution.q)
    report.update({"pressures_kPa": (solution.pressures / P_UNIT).tolist(),
                   "payload_kg": solution.payload, "stable": solution.stable,
                   "min_stiffness_N_per_m": solution.min_stiffness,
                   "residual_N": solution.residual})
    return report


def _solution_text(report) -> str:
    pressures = ", ".join(f"{p:.1f}" for p in report["pressures_kPa"])
    return (_pose_text(report) + f"\npressures (kPa gauge): {pressures}\n"
            f"payload {report['payload_kg'] * 1e3:g} g, "
            f"{'stable' if report['stable'] else 'UNSTABLE'} equilibrium "
            f"(smallest stiffness {report['min_stiffness_N_per_m']:.4g} N/m)")


def _run_pose(args):
    import numpy as np

    from ..cli import emit
    from .statics import check_angles, target_q
    description = _description(args)
    if args.q is not None:
        q = _quantities(args.q, "length", "q", description.n_q)
    elif args.theta is not None:
        theta = _quantities(args.theta, "angle", "theta", description.n_sections)
        phi = (_quantities(args.phi, "angle", "phi", description.n_sections)
               if args.phi is not None else np.zeros(description.n_sections))
        theta, phi = check_angles(theta, phi, description.n_sections)
        q = target_q(description, theta, phi)
    else:
        q = np.zeros(description.n_q)
    report = pose_report(description, q)
    emit(report, args.json, _pose_text(report))
    return 0


def _run_statics(args):
    from ..cli import emit
    from .statics import forward_statics
    description = _description(args)
    pressures = _quantities(args.pressures, "pressure", "pressures", description.n_q)
    solution = forward_statics(_model(description), pressures, _payload(args, description))
    report = _solution_report(description, solution)
    emit(report, args.json, _solution_text(report))
    return 0


def _run_inverse(args):
    import numpy as np

    from ..cli import emit
    from .statics import inverse_statics, single_pam_inverse
    description = _description(args)
    model, payload = _model(description), _payload(args, description)
    n = description.n_sections
    if args.method == "single":
        if args.theta is None or args.active is None:
            raise InputError("--method single", None, "--theta and --active (PAM 1..3 per section)")
        theta = _quantities(args.theta, "angle", "theta", n)
        active = [int(a) - 1 for a in _quantities(args.active, "dimensionless", "active", n)]
        solution = single_pam_inverse(model, theta, active, payload)
    elif args.tip is not None:
        solution = inverse_statics(model, tip=_quantities(args.tip, "length", "tip", 3),
                                   payload=payload)
    elif args.theta is not None:
        theta = _quantities(args.theta, "angle", "theta", n)
        phi = (_quantities(args.phi, "angle", "phi", n) if args.phi is not None
               else np.zeros(n))
        solution = inverse_statics(model, theta=theta, phi=phi, payload=payload)
    else:
        raise InputError("target", None, "--theta (and --phi) per section, or --tip x,y,z")
    if args.proximal_slope is not None:
        from .statics import proximal_correction
        slope = parse_quantity(args.proximal_slope, "pressure", "proximal-slope")
        solution = proximal_correction(solution, description, slope)
    report = _solution_report(description, solution)
    report["method"] = args.method
    emit(report, args.json, _solution_text(report))
    return 0


def _run_workspace(args):
    import numpy as np

    from ..cli import emit
    from .experiments import ossicle_area_ratio
    description = _description(args)
    loads = _quantities(args.loads, "mass", "loads")
    if np.any(loads < 0.0):
        raise InputError("loads", args.loads, "masses >= 0")
    table, workspaces = ossicle_area_ratio(description, loads, n_steps=args.steps,
                                           shrink=args.shrink)
    if args.png:
        from .plots import plot_workspace
        plot_workspace(workspaces, args.png)
    rows = table.to_dict(orient="records")
    text = "\n".join(f"load {r['load_g']:6.1f} g: area with ossicles {r['area_ossicles_cm2']:8.2f}"
                     f" cm^2, without {r['area_none_cm2']:8.2f} cm^2, ratio {r['ratio']:.3f}"
                     for r in rows)
    emit({"shrink": args.shrink, "steps": args.steps, "rows": rows}, args.json, text)
    return 0


def _run_plot(args):
    import numpy as np

    from ..cli import emit
    from . import plots
    from .statics import forward_statics
    description = _description(args)
    if args.what == "arm":
        pressures = (_quantities(args.pressures, "pressure", "pressures", description.n_q)
                     if args.pressures else np.zeros(description.n_q))
        solution = forward_statics(_model(description), pressures, _payload(args, description))
        path = plots.plot_arm(description, solution.q, args.out)
    elif args.what == "pressure-angle":
        from .experiments import bending_experiment
        path = plots.plot_pressure_angle(bending_experiment(), args.out)
    else:
        from .experiments import ossicle_area_ratio
        _, workspaces = ossicle_area_ratio(description, [0.0, 0.25], n_steps=args.steps)
        path = plots.plot_workspace(workspaces, args.out)
    emit({"png": str(path)}, args.json, f"wrote {path}")
    return 0


def _common(parser):
    parser.add_argument("--arm", help="arm description TOML file (default: the seed's arm)")
    parser.add_argument("--sections", type=int, default=3,
                        help="number of sections of the default arm (default 3)")
    parser.add_argument("--no-ossicles", action="store_true", help="remove the ossicles")
    parser.add_argument("--payload", help="tip payload, e.g. 250g (default: the description's)")
    parser.add_argument("--json", action="store_true", help="print JSON")


def register(subparsers) -> None:
    """Add the `arm` command group to the pamarm command."""
    arm = subparsers.add_parser("arm", help="arm kinematics, statics, workspace and plots",
                                description=__doc__.splitlines()[0])
    commands = arm.add_subparsers(dest="arm_command", required=True)

    pose = commands.add_parser("pose", help="pose from PAM length changes or angles")
    _common(pose)
    pose.add_argument("--q", help="3 N PAM length changes, e.g. -1cm,0,0,... (+ = longer)")
    pose.add_argument("--theta", help="bending angle per section, e.g. 30deg,0,0")
    pose.add_argument("--phi", help="bending plane per section (default 0)")
    pose.set_defaults(run=_run_pose)

    statics = commands.add_parser("statics", help="equilibrium pose for given pressures")
    _common(statics)
    statics.add_argument("--pressures", required=True,
                         help="3 N gauge pressures, e.g. 300kPa,0,0,0,0,0,0,0,0")
    statics.set_defaults(run=_run_statics)

    inverse = commands.add_parser("inverse", help="pressures for a target pose")
    _common(inverse)
    inverse.add_argument("--theta", help="target bending angle per section")
    inverse.add_argument("--phi", help="target bending plane per section (default 0)")
    inverse.add_argument("--tip", help="target tip position x,y,z, e.g. 5cm,0,80cm")
    inverse.add_argument("--method", choices=("min-pressure", "single"), default="min-pressure",
                         help="minimum-pressure IPOPT (default) or the seed's single-PAM rule")
    inverse.add_argument("--active", help="with --method single: active PAM (1..3) per section")
    inverse.add_argument("--proximal-slope",
                         help="Fig. 6.5 correction: pressure added per N m of load moment "
                              "above 0.825 in-lb, e.g. 100kPa")
    inverse.set_defaults(run=_run_inverse)

    workspace = commands.add_parser("workspace", help="27-combination workspace area ratio")
    _common(workspace)
    workspace.add_argument("--loads", default="0g,50g,110g,170g,250g", help="tip loads")
    workspace.add_argument("--steps", type=int, default=8, help="pressure steps per section")
    workspace.add_argument("--shrink", type=float, default=0.091,
                           help="concave-hull shrink factor, 0 = convex (seed: 0.091)")
    workspace.add_argument("--png", help="also write the workspace picture here")
    workspace.set_defaults(run=_run_workspace)

    plot = commands.add_parser("plot", help="write a PNG picture")
    _common(plot)
    plot.add_argument("what", choices=("arm", "pressure-angle", "workspace"))
    plot.add_argument("--out", required=True, help="PNG file to write")
    plot.add_argument("--pressures", help="with 'arm': gauge pressures (default all 0)")
    plot.add_argument("--steps", type=int, default=6, help="with 'workspace': pressure steps")
    plot.set_defaults(run=_run_plot)
