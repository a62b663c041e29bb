"""`pamarm arm pose|statics|inverse|workspace|plot`: the arm's kinematics, statics and workspace.

Quantities may carry units ('27cm', '300kPa', '250g', '30deg'); pressures are gauge.
Every command prints text, or JSON with --json; bad input exits with status 2.
numpy and the arm's models are imported by the command that runs, not when the parser is
built, so that `pamarm --help` answers at once.
"""

from ..cli import HelpWithDefaults, emit, refuse_options
from ..errors import InputError, require_integer, require_number
from ..units import parse_quantity

DEFAULT_SECTIONS = 3
"""Sections of the seed's arm, used when neither --arm nor --sections says otherwise."""

DEFAULT_PLOT_STEPS = 6
"""Pressure steps per section of `plot workspace` when --steps is not given."""

P_UNIT = 1e3

SEED_MAX_PRESSURE_KPA = 621.0
"""The seed's highest test pressure (90 psi) in kPa, for the help text; the checks use
pamarm.arm.statics.P_MAX_GAUGE (tests/test_cli_bad_inputs_pam_arm.py keeps them equal)."""


def _items(text, field, count=None):
    """The comma-separated items of an option as written, optionally exactly count of them."""
    items = [item.strip() for item in str(text).split(",")]
    if count is not None and len(items) != count:
        raise InputError(field, text, f"{count} comma-separated values")
    return items


def _quantities(text, dimension, field, count=None):
    """Comma-separated quantities ('1cm,0,-2mm') to SI floats, optionally exactly count of them."""
    import numpy as np

    return np.array([parse_quantity(item, dimension, f"{field}[{k}]")
                     for k, item in enumerate(_items(text, field, count))])


def _pressures(text, field, count):
    """count gauge pressures (Pa), each in the seed's test range 0..621 kPa (90 psi)."""
    from .statics import P_MAX_GAUGE

    pressures = _quantities(text, "pressure", field, count)
    for k, (item, value) in enumerate(zip(_items(text, field), pressures)):
        if not 0.0 <= value <= P_MAX_GAUGE:
            raise InputError(f"{field}[{k}]", item, f"a gauge pressure in "
                             f"0..{P_MAX_GAUGE / P_UNIT:g} kPa (the seed's range)")
    return pressures


def _bending_angles(text, field, count):
    """count bending angles (rad) in [0, 180) deg: a section bends at most half a turn."""
    import numpy as np

    angles = _quantities(text, "angle", field, count)
    for k, (item, value) in enumerate(zip(_items(text, field), angles)):
        if not 0.0 <= value < np.pi:
            raise InputError(f"{field}[{k}]", item, "a bending angle in [0, 180) deg")
    return angles


def _length_changes(text, description):
    """--q: the 3 N PAM length changes (m), each PAM within its braid model's lengths and each
    section bent less than half a turn (what the pose, the statics and the seed cover)."""
    import numpy as np

    from .description import PAMS_PER_SECTION
    from .kinematics import pam_length_limits, section_shape

    q = _quantities(text, "length", "--q", description.n_q)
    rest = np.repeat([section.rest_length for section in description.sections], PAMS_PER_SECTION)
    shortest, longest = pam_length_limits(description)
    low, high = 100 * (shortest - rest), 100 * (longest - rest)
    for k, item in enumerate(_items(text, "--q")):
        if not shortest[k] < rest[k] + q[k] < longest[k]:
            raise InputError(f"--q[{k}]", item, f"a length change in ({low[k]:.4g}, "
                             f"{high[k]:.4g}) cm, where the PAM model holds")
    for i, section in enumerate(description.sections):
        pams = q[PAMS_PER_SECTION * i:PAMS_PER_SECTION * (i + 1)]
        theta = section_shape(pams, section.radius, section.pam_angles)[1]
        if not theta < np.pi:
            raise InputError("--q", text, "length changes that bend each section less than "
                             f"180 deg (section {i + 1} bends {np.degrees(theta):.0f} deg)")
    return q


def _description(args):
    """Arm description from --arm FILE or the seed's default with --sections N."""
    from .description import default_arm, load_arm
    if args.arm:
        refuse_options(args, ("--sections",), "beside --arm (the file gives the sections)")
        description = load_arm(args.arm)
    else:
        sections = DEFAULT_SECTIONS if args.sections is None else args.sections
        description = default_arm(require_integer("--sections", sections, 1))
    if args.no_ossicles:
        from .experiments import with_ossicles
        description = with_ossicles(description, False)
    return description


def _model(description):
    from .dynamics import SEED_PHYSICS, ArmModel
    return ArmModel(description, **SEED_PHYSICS)


def _payload(args, description):
    if args.payload is None:
        return description.payload_mass
    mass = parse_quantity(args.payload, "mass", "--payload")
    if mass < 0.0:
        raise InputError("--payload", args.payload, "a mass >= 0")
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

    from .statics import target_q
    description = _description(args)
    if args.q is not None:
        refuse_options(args, ("--theta", "--phi"), "beside --q (give one or the other)")
        q = _length_changes(args.q, description)
    elif args.theta is not None:
        theta, phi = _angles(args, description.n_sections)
        q = target_q(description, theta, phi)
    else:
        refuse_options(args, ("--phi",), "without --theta")
        q = np.zeros(description.n_q)
    report = pose_report(description, q)
    emit(report, args.json, _pose_text(report))
    return 0


def _run_statics(args):
    from .statics import forward_statics
    description = _description(args)
    pressures = _pressures(args.pressures, "--pressures", description.n_q)
    solution = forward_statics(_model(description), pressures, _payload(args, description))
    report = _solution_report(description, solution)
    emit(report, args.json, _solution_text(report))
    return 0


def _angles(args, n_sections):
    """--theta (and --phi, default 0) per section as radians."""
    import numpy as np

    theta = _bending_angles(args.theta, "--theta", n_sections)
    phi = (_quantities(args.phi, "angle", "--phi", n_sections) if args.phi is not None
           else np.zeros(n_sections))
    return theta, phi


def _active_pams(text, n_sections):
    """--active as the seed numbers PAMs, 1..3 per section, returned 0-based for the statics."""
    active = []
    for k, item in enumerate(_items(text, "--active", n_sections)):
        if item not in ("1", "2", "3"):
            raise InputError(f"--active[{k}]", item, "a PAM number 1, 2 or 3")
        active.append(int(item) - 1)
    return active


def _run_inverse(args):
    from .statics import inverse_statics, single_pam_inverse
    description = _description(args)
    n = description.n_sections
    payload = _payload(args, description)
    slope = None
    if args.proximal_slope is not None:
        slope = parse_quantity(args.proximal_slope, "pressure", "--proximal-slope")
        if slope < 0.0:
            raise InputError("--proximal-slope", args.proximal_slope, "a pressure >= 0 per N m")
    if args.method == "single":
        if args.theta is None or args.active is None:
            raise InputError("--method", "single", "--theta and --active (PAM 1..3 per section)")
        refuse_options(args, ("--tip", "--phi"),
                        "with --method single (it takes --theta and --active)")
        theta = _bending_angles(args.theta, "--theta", n)
        active = _active_pams(args.active, n)
        solution = single_pam_inverse(_model(description), theta, active, payload)
    elif args.tip is not None:
        refuse_options(args, ("--theta", "--phi", "--active"),
                        "beside --tip (give one or the other)")
        tip = _quantities(args.tip, "length", "--tip", 3)
        solution = inverse_statics(_model(description), tip=tip, payload=payload)
    elif args.theta is not None:
        refuse_options(args, ("--active",),
                        "with --method min-pressure (only --method single takes it)")
        theta, phi = _angles(args, n)
        solution = inverse_statics(_model(description), theta=theta, phi=phi, payload=payload)
    else:
        raise InputError("target", None, "--theta (and --phi) per section, or --tip x,y,z")
    if slope is not None:
        from .statics import proximal_correction
        solution = proximal_correction(solution, description, slope)
    report = _solution_report(description, solution)
    report["method"] = args.method
    emit(report, args.json, _solution_text(report))
    return 0


def _run_workspace(args):
    from .experiments import ossicle_area_ratio
    refuse_options(args, ("--no-ossicles",), "with workspace (it compares the arm with and "
                   "without ossicles)")
    description = _description(args)
    loads = _quantities(args.loads, "mass", "--loads")
    for k, (item, load) in enumerate(zip(_items(args.loads, "--loads"), loads)):
        if load < 0.0:
            raise InputError(f"--loads[{k}]", item, "a mass >= 0")
    require_integer("--steps", args.steps, 1)
    require_number("--shrink", args.shrink, 0.0, 1.0)
    if args.png:
        from .plots import check_image_path
        check_image_path(args.png, "--png")
    table, workspaces = ossicle_area_ratio(description, loads, n_steps=args.steps,
                                           shrink=args.shrink)
    if args.png:
        from .plots import plot_workspace
        plot_workspace(workspaces, args.png)
    rows = table.to_dict(orient="records")
    text = "\n".join(f"load {r['load_g']:6.1f} g: area with ossicles {r['area_ossicles_cm2']:8.2f}"
                     f" cm^2, without {r['area_none_cm2']:8.2f} cm^2, ratio {r['ratio']:.3f}"
                     for r in rows)
    points = [{"load_g": space.payload * 1e3, "ossicles": space.ossicles,
               "tips_m": {"-".join(str(j + 1) for j in combination): trace.tolist()
                          for combination, trace in space.traces.items()}}
              for space in workspaces]
    emit({"shrink": args.shrink, "steps": args.steps, "rows": rows, "points": points},
         args.json, text)
    return 0


def _run_plot(args):
    import numpy as np

    from . import plots
    from .statics import forward_statics
    out = plots.check_image_path(args.out, "--out")
    if args.what == "pressure-angle":
        refuse_options(args, ("--arm", "--sections", "--no-ossicles", "--payload"),
                       "with 'pressure-angle' (the seed's one-section arm, with and without "
                       "ossicles, at the seed's loads)")
    if args.what == "workspace":
        refuse_options(args, ("--payload", "--no-ossicles"), "with 'workspace' (it shows 0 g and "
                       "250 g, with and without ossicles)")
    description = _description(args)
    if args.what != "arm":
        refuse_options(args, ("--pressures",), f"with '{args.what}' (only 'arm' takes it)")
    if args.what != "workspace":
        refuse_options(args, ("--steps",), f"with '{args.what}' (only 'workspace' takes it)")
    if args.what == "arm":
        pressures = (_pressures(args.pressures, "--pressures", description.n_q)
                     if args.pressures else np.zeros(description.n_q))
        solution = forward_statics(_model(description), pressures, _payload(args, description))
        path = plots.plot_arm(description, solution.q, out)
    elif args.what == "pressure-angle":
        from .experiments import bending_experiment
        path = plots.plot_pressure_angle(bending_experiment(), out)
    else:
        from .experiments import ossicle_area_ratio
        steps = DEFAULT_PLOT_STEPS if args.steps is None else args.steps
        require_integer("--steps", steps, 1)
        _, workspaces = ossicle_area_ratio(description, [0.0, 0.25], n_steps=steps)
        path = plots.plot_workspace(workspaces, out)
    emit({"png": str(path)}, args.json, f"wrote {path}")
    return 0


def _common(parser, payload: bool):
    """Options every arm command shares: the arm, its sections, ossicles, JSON (and payload)."""
    parser.add_argument("--arm", help="arm description TOML file (default: the seed's arm)")
    parser.add_argument("--sections", type=int,
                        help=f"number of sections of the seed's arm, without --arm "
                             f"(default: {DEFAULT_SECTIONS})")
    parser.add_argument("--no-ossicles", action="store_true",
                        help="remove the ossicle structure from every section")
    if payload:
        parser.add_argument("--payload", help="tip payload, e.g. 250g (default: the arm "
                                              "description's, 0 g for the seed's arm)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")


def register(subparsers) -> None:
    """Add the `arm` command group to the pamarm command."""
    arm = subparsers.add_parser("arm", help="arm kinematics, statics, workspace and plots",
                                description=__doc__.splitlines()[0])
    commands = arm.add_subparsers(dest="command", required=True)

    def command(name, run, help, payload):
        parser = commands.add_parser(name, help=help, description=help,
                                     formatter_class=HelpWithDefaults)
        _common(parser, payload)
        parser.set_defaults(run=run)
        return parser

    pressures_help = ("gauge pressures, one per PAM: 3 per section (9 for the seed's 3-section "
                      f"arm), each in 0..{SEED_MAX_PRESSURE_KPA:g} kPa, e.g. 300kPa,0,0,0,0,0,0,0,0")

    pose = command("pose", _run_pose, "pose from PAM length changes or bending angles", False)
    pose.add_argument("--q", help="PAM length changes, one per PAM: 3 per section (+ = longer), "
                                  "e.g. -1cm,0,0,0,0,0,0,0,0 (default: all 0, straight)")
    pose.add_argument("--theta", help="instead of --q: bending angle per section, each in "
                                      "[0, 180) deg, e.g. 30deg,0,0")
    pose.add_argument("--phi", help="with --theta: bending plane per section (default: 0 each)")

    statics = command("statics", _run_statics, "equilibrium pose for given pressures", True)
    statics.add_argument("--pressures", required=True, help=pressures_help)

    inverse = command("inverse", _run_inverse, "pressures for a target pose", True)
    inverse.add_argument("--theta", help="target bending angle per section, each in "
                                         "[0, 180) deg, e.g. 30deg,0,0")
    inverse.add_argument("--phi", help="with --theta: target bending plane per section "
                                       "(default: 0 each)")
    inverse.add_argument("--tip", help="instead of --theta: target tip position x,y,z, "
                                       "e.g. 5cm,0,80cm")
    inverse.add_argument("--method", choices=("min-pressure", "single"), default="min-pressure",
                         help="min-pressure: least total pressure (IPOPT); single: the seed's "
                              "one-active-PAM rule (Secs. 5.3-5.4)")
    inverse.add_argument("--active", help="with --method single: the active PAM per section, "
                                          "numbered 1..3 as in the seed, e.g. 1,2,1")
    inverse.add_argument("--proximal-slope",
                         help="Fig. 6.5 correction: pressure added per N m of load moment "
                              "above 0.825 in-lb, e.g. 100kPa (default: no correction)")

    workspace = command("workspace", _run_workspace,
                        "workspace areas with and without ossicles (seed Fig. 6.11)", False)
    workspace.add_argument("--loads", default="0g,50g,110g,170g,250g",
                           help="tip loads, comma-separated")
    workspace.add_argument("--steps", type=int, default=8,
                           help="pressure steps of each active PAM's ramp to 621 kPa")
    workspace.add_argument("--shrink", type=float, default=0.091,
                           help="boundary shrink factor in [0, 1], 0 = convex hull (seed "
                                "Sec. 6.3.2)")
    workspace.add_argument("--png", help="also write the workspace picture to this file")

    plot = command("plot", _run_plot, "write a picture of a pose, the seed's pressure-angle "
                                      "curves or the workspace", True)
    plot.add_argument("what", choices=("arm", "pressure-angle", "workspace"),
                      help="arm: the pose at --pressures; pressure-angle: the seed's "
                           "one-section experiment (Fig. 5.8); workspace: the areas at 0 g and "
                           "250 g, with and without ossicles")
    plot.add_argument("--out", required=True,
                      help="picture file to write (.png, .pdf, .svg, .jpg)")
    plot.add_argument("--pressures", help="with 'arm': " + pressures_help + " (default: all 0)")
    plot.add_argument("--steps", type=int, help="with 'workspace': pressure steps of each ramp "
                                                f"(default: {DEFAULT_PLOT_STEPS})")
