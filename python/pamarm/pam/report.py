"""The PAM characterization report: plots and a metrics table (CSV + Markdown) in one folder.

For a preset: the seed's isobaric metrics (Sec. 3.4) at the test pressures, force-contraction
curves, the braid-angle study (Figs. 3.16-3.21) and the bladder-thickness study (Figs. 2.14,
2.15). For a measured data set: the same for the identified PAM, with the data overlaid,
the fit errors (Eqs. 2.14-2.20) and, on request, the structure search (Fig. 2.10).
"""

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError, NoSolutionError
from . import plots, studies
from .metrics import summary
from .structure_search import search_table

SEED_TEST_PRESSURES = np.arange(3, 9) * 68.95e3
"""207-552 kPa in 69 kPa (10 psi) steps: the Ch. 3 test pressures (Sec. 3.2)."""

METRIC_COLUMNS = (
    ("pressure", "pressure, kPa", 1e-3),
    ("blocked_force", "blocked force, N", 1.0),
    ("free_stroke", "free stroke, %", 100.0),
    ("cycle_work", "cycle work, J", 1.0),
    ("max_internal_volume", "max volume, cm^3", 1e6),
    ("cycle_efficiency", "efficiency, %", 100.0),
    ("work_density", "work density, kJ/m^3", 1e-3),
)


@dataclass
class Report:
    """What a report wrote: the folder, every file, the metrics table and a short summary."""

    out_dir: Path
    files: list
    metrics: pd.DataFrame
    summary: dict = field(default_factory=dict)

    def summary_text(self) -> str:
        lines = [f"pamarm pam report: {self.summary['pam']} ({self.summary['kind']}, "
                 f"{self.summary['model']}) -> {self.out_dir}"]
        if "fit" in self.summary:
            fit = self.summary["fit"]
            lines.append(f"  fitted {fit['structure']} to {fit['data']}: RMS "
                         f"{fit['rms_percent']:.2f} %, max {fit['max_percent']:.2f} % of the "
                         f"largest force, Delta {fit['delta_percent']:.2f} %")
        for row in self.summary["pressures"]:
            lines.append(f"  {row['pressure_kPa']:6.0f} kPa: blocked force "
                         f"{row['blocked_force_N']:8.1f} N, free stroke "
                         f"{row['free_stroke_percent']:5.1f} %, cycle work {row['cycle_work_J']:.3g} J")
        lines.append(f"  wrote {len(self.files)} files (report.md, metrics.csv, PNG figures)")
        return "\n".join(lines)


def metrics_table(p, pressures, model="force_balance") -> pd.DataFrame:
    """Seed Sec. 3.4 isobaric metrics per pressure (SI); NaN where there is no free stroke."""
    rows = []
    for pressure in pressures:
        try:
            row = summary(p, float(pressure), model)
        except NoSolutionError:
            row = {"preset": p.name, "kind": p.kind, "model": model, "pressure": float(pressure)}
        rows.append(row)
    frame = pd.DataFrame(rows)
    for column, _, _ in METRIC_COLUMNS:
        if column not in frame:
            frame[column] = math.nan
    return frame


def markdown_table(frame: pd.DataFrame, columns=None, digits: int = 4) -> str:
    """A pipe table of the frame; columns = [(name, header, scale)] or all columns as they are."""
    columns = columns or [(c, c, 1.0) for c in frame.columns]
    lines = ["| " + " | ".join(h for _, h, _ in columns) + " |",
             "|" + "|".join("---:" for _ in columns) + "|"]
    for _, row in frame.iterrows():
        cells = []
        for name, _, scale in columns:
            value = row[name]
            if isinstance(value, (int, float, np.floating)) and not isinstance(value, bool):
                cells.append("n/a" if not np.isfinite(value) else f"{value * scale:.{digits}g}")
            else:
                cells.append(str(value))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def check_out_dir(out_dir, field: str = "out_dir") -> Path:
    """out_dir as a Path, refused when it exists as a file: the report writes several files into it.

    The CLI calls this before it fits anything, so that a wrong --out costs no work.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(field, str(out_dir), "a folder for the report (this is a file)")
    return out


def write_report(out_dir, p, *, model="force_balance", pressures=None, data=None,
                 identification=None, search=None, include_studies=True,
                 include_arm=False) -> Report:
    """Write the characterization report for PAM p into out_dir and return what was written.

    data: a ForceMap to overlay; identification: the fit that produced p; search: ranked
    structure-search results (pamarm.pam.structure_search) to tabulate and plot;
    include_arm: append the seed arm's experiments (pamarm.arm.report) under out_dir/arm.
    """
    out = check_out_dir(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if pressures is None:
        pressures = SEED_TEST_PRESSURES if data is None else _spread(data.pressures, 8)
    files = []
    frame = metrics_table(p, pressures, model)
    frame.to_csv(out / "metrics.csv", index=False)
    (out / "metrics.md").write_text(markdown_table(frame, METRIC_COLUMNS) + "\n")
    files += [out / "metrics.csv", out / "metrics.md"]
    files.append(plots.force_contraction_plot(p, out / "force_contraction.png", pressures,
                                              model, data=data))
    sections = [f"# PAM characterization: {p.name}", "",
                f"{p.kind} PAM, model `{model}`, source: {p.source}", "",
                _parameter_lines(p), "", "## Isobaric metrics (seed Sec. 3.4)", "",
                markdown_table(frame, METRIC_COLUMNS), "",
                "![force-contraction](force_contraction.png)", ""]
    summary_info = {"pam": p.name, "kind": p.kind, "model": model,
                    "pressures": [_summary_row(row) for _, row in frame.iterrows()]}
    if identification is not None:
        fit = search_table([identification])
        fit.to_csv(out / "fit_errors.csv", index=False)
        (out / "fit.json").write_text(json.dumps(identification.to_dict(), indent=2,
                                                 default=float) + "\n")
        files += [out / "fit_errors.csv", out / "fit.json"]
        sections += ["## Identification (seed Sec. 2.4)", "",
                     f"Data: `{data.source if data is not None else ''}`; fitted: "
                     f"{', '.join(identification.fitted) or 'law only'}; IPOPT: "
                     f"{identification.status}.", "", markdown_table(fit), ""]
        e = identification.errors
        summary_info["fit"] = {"structure": fit["structure"].iloc[0],
                               "data": data.source if data is not None else "",
                               "rms_percent": e.rms_percent, "max_percent": e.max_percent,
                               "delta_percent": e.delta_percent}
    if search:
        table = search_table(search)
        table.to_csv(out / "structure_search.csv", index=False)
        files += [out / "structure_search.csv",
                  plots.structure_search_plot(table, out / "structure_search.png")]
        sections += ["## Model-structure search (seed Fig. 2.10)", "", markdown_table(table), "",
                     "![structure search](structure_search.png)", ""]
    if include_studies:
        files += _studies(out, p, model, sections)
    if include_arm:
        from ..arm.report import arm_report

        arm_files = arm_report(out / "arm")
        files += arm_files
        sections += ["## The seed's arm (Ch. 5-6)", "",
                     "Calibrated on Ch. 5 only; Ch. 6 run unchanged (docs/arm_statics.md):", "",
                     markdown_table(pd.read_csv(out / "arm" / "seed_comparison.csv")), ""]
        sections += [f"![{f.stem}](arm/{f.name})" for f in arm_files if f.suffix == ".png"]
        sections.append("")
    (out / "report.md").write_text("\n".join(sections) + "\n")
    files.append(out / "report.md")
    return Report(out_dir=out, files=files, metrics=frame, summary=summary_info)


def _studies(out, p, model, sections) -> list:
    """Braid-angle study over the Sec. 3.4.1 PAMs plus p, and the Table 2.2 thickness study."""
    pams = studies.section_3_4_1_pams()
    if p.name not in {q.name for q in pams}:
        pams.append(p)
    braid = studies.braid_angle_study(pams, model=model)
    braid.to_csv(out / "braid_angle_study.csv", index=False)
    thickness = studies.bladder_thickness_study(model=model)
    thickness.to_csv(out / "bladder_thickness_study.csv", index=False)
    figures = plots.braid_angle_study_plots(braid, out) + plots.bladder_thickness_plots(thickness, out)
    sections += ["## Braid-angle study (seed Sec. 3.4.3, Figs. 3.16-3.21)", "",
                 "The Sec. 3.4.1 PAM set (19 cm, P_DB 75.85 kPa) and this PAM, at "
                 f"{braid['pressure'].iloc[0] / 1e3:.0f} kPa.", ""]
    sections += [f"![{f.stem}]({f.name})" for f in figures[:6]]
    sections += ["", "## Bladder-thickness study (seed Sec. 2.4.1, Figs. 2.14, 2.15)", ""]
    sections += [f"![{f.stem}]({f.name})" for f in figures[6:]]
    return [out / "braid_angle_study.csv", out / "bladder_thickness_study.csv"] + figures


def _parameter_lines(p) -> str:
    """The PAM's parameters as a Markdown list in readable units."""
    powers = p.stress_powers
    law = ", ".join(f"E{i}I = {p.stress_intercepts[i - 1] / 1e3:.4g} kPa, "
                    f"E{i}S = {p.stress_slopes[i - 1]:.4g}" for i in powers) or "none"
    return "\n".join([
        f"- rest length L0 = {p.rest_length * 100:.4g} cm, outer radius R0 = "
        f"{p.outer_radius * 1e3:.4g} mm, bladder thickness t0 = {p.bladder_thickness * 1e3:.4g} mm",
        f"- braid angle theta0 = {math.degrees(p.braid_angle):.4g} deg, dead band P_DB = "
        f"{p.deadband_pressure / 1e3:.4g} kPa, thickness term (Eq. 2.4): {p.thickness_term}",
        f"- bladder law (Eq. 2.12): {law}; Mooney-Rivlin C10 = {p.c10 / 1e3:.4g} kPa, "
        f"C01 = {p.c01 / 1e3:.4g} kPa"])


def _summary_row(row) -> dict:
    return {"pressure_kPa": row["pressure"] / 1e3, "blocked_force_N": row["blocked_force"],
            "free_stroke_percent": 100 * row["free_stroke"], "cycle_work_J": row["cycle_work"]}


def _spread(values, count):
    """Up to count values spread evenly over a sorted array (always the first and last)."""
    values = np.asarray(values)
    if len(values) <= count:
        return values
    return values[np.unique(np.linspace(0, len(values) - 1, count).round().astype(int))]
