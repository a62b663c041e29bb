"""`pamarm pam presets|force|metrics|fit|search|report`: PAM models, metrics, identification.

Pressures on the command line are gauge (as in the seed); quantities take units
(552kPa, 80psi, 27cm). Every command has --json for scripts.

The models, the identification and the report (CasADi, numpy, pandas, matplotlib) are
imported by the command that runs, not when the parser is built, so that `pamarm --help`
answers at once; the parser's model choices are therefore spelled out here.
"""

import math

from ..cli import HelpWithDefaults, emit, note_progress, refuse_options
from ..errors import InputError
from ..units import parse_quantity

MODELS = ("gaylord", "force_balance", "mooney_rivlin")
"""Choices of --model: pamarm.pam.models.MODELS (tests/test_cli_front_door.py keeps them equal)."""

FITTABLE_MODELS = ("force_balance", "mooney_rivlin")
"""Choices of `fit --model`: pamarm.pam.identification.FITTABLE_MODELS (same test)."""


MAX_GAUGE_PRESSURE = 1.0e6
"""Highest gauge pressure (Pa) the pam commands accept: the seed tests its PAMs up to
621 kPa (90 psi); 1 MPa leaves room for other PAMs, and anything above is a typo
(1GPa for 1MPa) rather than a pressure a McKibben muscle holds."""


def _items(text, field):
    """The comma-separated items of an option ('207kPa, 552kPa' -> ['207kPa', '552kPa'])."""
    items = [item.strip() for item in str(text).split(",") if item.strip()]
    if not items:
        raise InputError(field, text, "one or more comma-separated values")
    return items


def _pressures(text, field="--pressure"):
    """Gauge pressures (Pa) from '207kPa,80psi', each in 0..MAX_GAUGE_PRESSURE."""
    pressures = []
    for item in _items(text, field):
        value = parse_quantity(item, "pressure", field)
        if not 0.0 <= value <= MAX_GAUGE_PRESSURE:
            raise InputError(field, item,
                             f"a gauge pressure in 0..{MAX_GAUGE_PRESSURE / 1e3:g} kPa")
        pressures.append(value)
    return pressures


def _lengths(args, p):
    """PAM lengths (m) from --length or --contraction, each where p's braid model is defined.

    The force models hold between the lengths where the bladder fills the braid and where its
    bore closes (pamarm.pam.geometry.length_limits); outside them the force is undefined (NaN),
    so such a length is refused naming the option the user wrote and the valid range in its terms.
    """
    from .geometry import length_limits

    shortest, longest = length_limits(p)
    lengths = []
    if args.length is not None:
        for item in _items(args.length, "--length"):
            length = parse_quantity(item, "length", "--length")
            if not shortest < length < longest:
                raise InputError("--length", item, f"a length in ({100 * shortest:.4g}, "
                                 f"{100 * longest:.4g}) cm, where the {p.name} model is defined")
            lengths.append(length)
        return lengths
    most, least = 1.0 - shortest / p.rest_length, 1.0 - longest / p.rest_length
    for item in _items(args.contraction, "--contraction"):
        contraction = parse_quantity(item, "dimensionless", "--contraction")
        if not least < contraction < most:
            raise InputError("--contraction", item, f"a contraction in ({100 * least:.4g}, "
                             f"{100 * most:.4g}) %, where the {p.name} model is defined")
        lengths.append(p.rest_length * (1.0 - contraction))
    return lengths


def _read_data(args):
    """The force map named on the command line, with --rest-length/--*-diameter overrides."""
    from .force_map import read_force_map

    overrides = {}
    for option, key in (("rest_length", "rest_length"), ("inner_diameter", "inner_diameter"),
                        ("outer_diameter", "outer_diameter")):
        value = getattr(args, option, None)
        if value is not None:
            overrides[key] = parse_quantity(value, "length", "--" + option.replace("_", "-"))
            if overrides[key] <= 0:
                raise InputError("--" + option.replace("_", "-"), value, "a positive length")
    return read_force_map(args.data, **overrides)


def _fit_options(args):
    """Keyword arguments of identify()/search_structures() from the fit options."""
    from .identification import GEOMETRY_FIELDS
    from .presets import load_preset

    fitted = None
    if args.fit is not None:
        fitted = tuple(item.strip() for item in args.fit.split(",") if item.strip())
        for item in fitted:
            if item not in GEOMETRY_FIELDS:
                raise InputError("--fit", item, f"names from {', '.join(GEOMETRY_FIELDS)}")
    return {"base": load_preset(args.preset) if args.preset else None, "fitted": fitted,
            "thickness_term": True if args.thickness_term else None}


def run_presets(args) -> int:
    """List the preset names, each with a line on what it is (from the TOML, no CasADi)."""
    from .presets import preset_descriptions

    descriptions = preset_descriptions()
    width = max(map(len, descriptions))
    emit(descriptions, args.json,
         "\n".join(f"{name:{width}s}  {line}" for name, line in descriptions.items()))
    return 0


def run_force(args) -> int:
    """Force at the given lengths or contractions and pressures."""
    from .models import force
    from .presets import load_preset

    p = load_preset(args.preset)
    pressures = _pressures(args.pressure)
    lengths = _lengths(args, p)
    rows = [{"pressure": P, "length": L, "contraction": 1.0 - L / p.rest_length,
             "force": float(force(p, L, P, args.model))} for P in pressures for L in lengths]
    text = "\n".join(f"P = {r['pressure'] / 1e3:8.1f} kPa  L = {r['length'] * 100:7.3f} cm  "
                     f"({100 * r['contraction']:6.2f} %)  F = {r['force']:10.3f} N" for r in rows)
    emit({"preset": p.name, "model": args.model, "rows": rows,
          "units": {"pressure": "Pa", "length": "m", "contraction": "1", "force": "N"}},
         args.json, text)
    return 0


def run_metrics(args) -> int:
    """Seed Sec. 3.4 isobaric metrics at one or more pressures."""
    from .metrics import SUMMARY_UNITS
    from .presets import load_preset
    from .report import metrics_table

    p = load_preset(args.preset)
    frame = metrics_table(p, _pressures(args.pressure), args.model)
    rows = [{**{k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in row.items()}, "units": SUMMARY_UNITS}
            for row in frame.to_dict(orient="records")]
    lines = []
    for r in rows:
        lines.append(f"{p.name} ({p.kind}, {args.model}) at {r['pressure'] / 1e3:.1f} kPa:")
        for key, unit, scale in (("blocked_force", "N", 1), ("free_stroke", "%", 100),
                                 ("cycle_work", "J", 1), ("max_internal_volume", "cm^3", 1e6),
                                 ("cycle_efficiency", "%", 100), ("work_density", "kJ/m^3", 1e-3)):
            value = r.get(key)
            lines.append(f"  {key:20s} " + ("n/a" if value is None else f"{value * scale:.4g} {unit}"))
    emit(rows[0] if len(rows) == 1 else rows, args.json, "\n".join(lines))
    return 0


def _fit_text(result) -> str:
    d = result.to_dict()
    e = d["errors"]
    lines = [f"{d['structure']} ({d['model']}), fitted {', '.join(d['fitted']) or 'law only'}, "
             f"IPOPT {d['status']}, {d['seconds']:.2f} s"]
    for key, value in d["parameters"].items():
        lines.append(f"  {key:22s} {value:.6g}")
    lines.append(f"  RMS error {e['rms_percent']:.3f} % and max error {e['max_percent']:.3f} % of "
                 f"the largest force; Delta (Eq. 2.14) {e['delta']:.3f} N "
                 f"({e['delta_percent']:.3f} %)")
    fmt = lambda v: "n/a" if v is None else f"{v:.2f} %"  # noqa: E731
    lines.append(f"  Delta_FB {fmt(e['blocked_force'])}, Delta_FC {fmt(e['free_contraction'])}, "
                 "Delta_IC " + ", ".join(f"{k} {fmt(v)}" for k, v in e["intermediate"].items()))
    return "\n".join(lines)


def run_fit(args) -> int:
    """Identify a model's parameters from a force-map CSV."""
    from .identification import identify

    from .presets import require_preset_name, save_preset

    if args.save_preset is not None:
        require_preset_name(args.save_preset)
    data = _read_data(args)
    result = identify(data, args.model, args.powers, **_fit_options(args))
    report, text = result.to_dict(), _fit_text(result)
    if args.save_preset is not None:
        path = save_preset(args.save_preset, result.parameters,
                           source=f"pamarm pam fit {args.data} ({report['structure']}, "
                                  f"{args.model})",
                           notes=f"RMS error {report['errors']['rms_percent']:.3f} % of the "
                                 "largest force")
        report["saved_preset"] = {"name": args.save_preset, "path": str(path)}
        text += f"\nsaved as preset {args.save_preset}: {path}"
    emit(report, args.json, text)
    return 0


def run_search(args) -> int:
    """Fit every bladder-law structure with the linear term and rank them (seed Fig. 2.10)."""
    from .identification import CONVERGED_STATUSES
    from .structure_search import search_structures, search_table

    data = _read_data(args)
    results = search_structures(data, **_fit_options(args))
    table = search_table(results)
    rows = [{k: (None if isinstance(v, float) and math.isnan(v) else v)
             for k, v in row.items()} for row in table.to_dict(orient="records")]
    lines = [f"{'rank':>4} {'structure':24s} {'terms':>5} {'Delta %':>8} {'RMS %':>7} {'max %':>7}"]
    lines += [f"{r['rank']:4d} {r['structure']:24s} {r['n_terms']:5d} {r['delta_percent']:8.3f} "
              f"{r['rms_percent']:7.3f} {r['max_percent']:7.3f}"
              + ("" if r["status"] in CONVERGED_STATUSES else f"  did not converge ({r['status']})")
              for r in rows]
    emit(rows, args.json, "\n".join(lines))
    return 0


def run_report(args) -> int:
    """Write the characterization report of a preset or of a PAM fitted to a data file."""
    from .presets import load_preset
    from .report import check_out_dir, write_report

    if args.data is None:
        if args.preset is None:
            raise InputError("--preset", None, "a preset name or a data file to fit")
        refuse_options(args, FIT_ONLY_OPTIONS, "without a force map to fit")
    elif args.search and args.model != "force_balance":
        raise InputError("--search", args.model, "--model force_balance (the structures are "
                         "its bladder laws)")
    check_out_dir(args.out, "--out")
    pressures = _pressures(args.pressure) if args.pressure else None
    data = identification = search = None
    if args.data is not None:
        from .identification import identify
        from .structure_search import search_structures

        data = _read_data(args)
        options = _fit_options(args)
        if args.search:
            search = search_structures(data, **options)
            identification = search[0]
        else:
            identification = identify(data, args.model, args.powers, **options)
        p, model = identification.parameters, identification.model
    else:
        p, model = load_preset(args.preset), args.model
    note_progress(f"{args.out} holds a partial report")
    report = write_report(args.out, p, model=model, pressures=pressures, data=data,
                          identification=identification, search=search,
                          include_studies=not args.no_studies, include_arm=args.arm)
    result = dict(report.summary, out=str(report.out_dir), files=[str(f) for f in report.files])
    emit(result, args.json, report.summary_text())
    return 0


PRESET_HELP = "PAM preset name (list them with `pamarm pam presets`)"
PRESSURE_HELP = (f"gauge pressure(s), comma-separated, each in 0..{MAX_GAUGE_PRESSURE / 1e3:g} kPa "
                 "(the seed tests to 621 kPa), e.g. 552kPa or 207kPa,80psi")
MODEL_HELP = ("force model: gaylord (Seed Eq. 1.1), force_balance (Eq. 2.4/3.2), "
              "mooney_rivlin (Eq. 4.26)")
POWERS_HELP = "bladder-law powers E1..E5 of the force-balance fit, comma-separated, with 1"
MAP_HELP = "force-map CSV (format: docs/pam_identification.md)"
BASE_PRESET_HELP = ("preset whose values stand for what the data sheet lacks (list them with "
                    "`pamarm pam presets`)")
FIT_ONLY_OPTIONS = ("--rest-length", "--inner-diameter", "--outer-diameter", "--fit",
                    "--thickness-term", "--search")
"""Options of `pam report` that only mean something when a force map is fitted."""


def _add_fit_options(parser, data_help, preset_help, data_required=True):
    """The force map and what stands for the data sheet's missing values (fit, search, report)."""
    parser.add_argument("data", nargs=None if data_required else "?", help=data_help)
    parser.add_argument("--preset", help=preset_help)
    parser.add_argument("--rest-length", help="rest length L0 instead of the file's, e.g. 29.6cm")
    parser.add_argument("--inner-diameter", help="inner diameter instead of the file's, e.g. 20mm")
    parser.add_argument("--outer-diameter", help="outer diameter instead of the file's, e.g. 25mm")
    parser.add_argument("--fit", help="geometry to fit, comma-separated from braid_angle, "
                                      "bladder_thickness, deadband_pressure (default: what "
                                      "data sheet and preset do not give)")
    parser.add_argument("--thickness-term", action="store_true",
                        help="fit Eq. 2.4 with the non-constant-thickness term instead of Eq. 3.2")


def register(subparsers) -> None:
    """Add `pamarm pam ...` to the top-level parser."""
    pam = subparsers.add_parser("pam", help="PAM force models, metrics, identification, report",
                                description=__doc__.splitlines()[0])
    commands = pam.add_subparsers(dest="command", required=True)

    def command(name, run, help):
        parser = commands.add_parser(name, help=help, description=help,
                                     formatter_class=HelpWithDefaults)
        parser.set_defaults(run=run)
        return parser

    def json_option(parser):
        parser.add_argument("--json", action="store_true", help="print JSON instead of text")

    json_option(command("presets", run_presets, "list the PAM presets (the seed's tables)"))

    f = command("force", run_force, "force at lengths or contractions and pressures")
    f.add_argument("--preset", required=True, help=PRESET_HELP)
    f.add_argument("--pressure", required=True, help=PRESSURE_HELP)
    where = f.add_mutually_exclusive_group()
    where.add_argument("--length", help="PAM lengths, comma-separated, e.g. 25cm,26cm")
    where.add_argument("--contraction", default="0,0.05,0.1,0.15,0.2",
                       help="contractions 1 - L/L0, comma-separated, e.g. 0.1 or 10%%")
    f.add_argument("--model", default="force_balance", choices=MODELS, help=MODEL_HELP)
    json_option(f)

    m = command("metrics", run_metrics, "blocked force, free stroke, work, efficiency "
                                        "(seed Sec. 3.4)")
    m.add_argument("--preset", required=True, help=PRESET_HELP)
    m.add_argument("--pressure", default="552kPa", help=PRESSURE_HELP)
    m.add_argument("--model", default="force_balance", choices=MODELS, help=MODEL_HELP)
    json_option(m)

    fit = command("fit", run_fit, "identify model parameters from a force-map CSV")
    _add_fit_options(fit, MAP_HELP, BASE_PRESET_HELP)
    fit.add_argument("--model", default="force_balance", choices=FITTABLE_MODELS,
                     help="model to fit: force_balance (seed Sec. 2.4) or mooney_rivlin (Sec. 4.3)")
    fit.add_argument("--powers", default="1,3", help=POWERS_HELP)
    fit.add_argument("--save-preset", metavar="NAME",
                     help="save the fitted PAM as preset NAME in the user's preset folder "
                          "($PAMARM_HOME/presets, else ~/.config/pamarm/presets), usable "
                          "wherever a preset name is (pam commands, arm descriptions, FMU "
                          "builds)")
    json_option(fit)

    search = command("search", run_search, "fit and rank every bladder-law structure "
                                           "(seed Fig. 2.10)")
    _add_fit_options(search, MAP_HELP, BASE_PRESET_HELP)
    json_option(search)

    report = command("report", run_report, "characterization report of a preset or of a "
                                           "force map's fit (plots, tables)")
    _add_fit_options(report, "force-map CSV to fit first (without it, --preset is reported)",
                     "preset to report, or with a force map the base of the fit (list them "
                     "with `pamarm pam presets`)", data_required=False)
    report.add_argument("--out", required=True, help="folder to write the report into")
    report.add_argument("--pressure", help="gauge pressures of the metrics table (default: the "
                                           "seed's 207..552 kPa, or those of the force map)")
    report.add_argument("--model", default="force_balance", choices=MODELS, help=MODEL_HELP)
    report.add_argument("--powers", default="1,3", help=POWERS_HELP)
    report.add_argument("--search", action="store_true",
                        help="with a force map: run the structure search, report the best")
    report.add_argument("--no-studies", action="store_true",
                        help="skip the braid-angle and bladder-thickness studies")
    report.add_argument("--arm", action="store_true",
                        help="append the seed arm's experiments (Ch. 5-6 figures)")
    json_option(report)
