"""What the bare sections of the seed's arm need to pass Ch. 6: the measured diagnosis.

Issue 16 item 1 proposes a bare (ossicle-free) section that may leave constant curvature
(two or more constant-curvature sub-segments) and names what could limit its curl and
axial collapse. This study measures, on the seed-physics model of pamarm.arm.experiments,
what each proposal does to the Ch. 5 calibration and to the Ch. 6 validation, each variant
recalibrated on Ch. 5 only (pam_confinement from the bare 500 g at 30 deg, Brent's method)
and then run through the Ch. 6 workspace study unchanged (27 motions, 8 pressure steps
per section, distal first; areas at s = 0.091 and the unloaded ratio averaged over the
shrink sweep). The ossicle arm is the model's own in every variant (its sections stay
constant curvature), so the variants differ only in the bare arm.

Variants of the bare section:

* baseline: `ArmModel(..., **SEED_PHYSICS)` (constant curvature, slack PAMs, buckling tubes);
* bending limit: the ossicles' 45 deg bending limit added to the bare sections (does the
  unloaded curl past 180 deg set the unloaded ratio?);
* tube bending: the latex tubes' own bending stiffness, E_1I (pi/4)(R0^4 - (R0 - t0)^4)
  theta^2 / (2 L_j) per PAM, no fitted number;
* no dead band: the arm PAM without its 186.8 kPa Ch. 3 dead band (the preset before issue
  16 item 4) in both arms;
* calibration load: the bare section calibrated at 450 g or 1.1 kg instead of 500 g (the
  loads Ch. 5 tested bound its capacity between them);
* post-buckling slope: the folded tubes' force rising faster than the elastica's (20 and
  60 N/m instead of F_cr / (2 L0));
* ramp ceiling: both arms ramped to 414, 345 or 276 kPa instead of 621 kPa in Ch. 5 (recalibrated)
  and Ch. 6 (the seed states no ceiling for its arm tests);
* stronger tubes: the baseline with pam_confinement far above Ch. 5's (what Ch. 6 would
  need; a diagnosis, not a calibration);
* K sub-segments (+ tube bending): every bare section as K constant-curvature arcs of
  h_i0/K in series, each with its own three PAM length changes (3 K coordinates per
  section). A PAM is 1/K of its law per sub-segment (energy U(L0 + K q_k)/K, so a taut
  PAM, whose tension is uniform, stretches uniformly), its tube one column on the whole
  PAM's compression (pamarm.arm.buckling), its bending stiffness per arc. K = 1 is the
  baseline (checked below to 1e-12); K sub-arcs with equal coordinates compose the
  constant-curvature arc exactly (checked below).

The study model lives here, not in ArmModel: the figures below show that none of these
brings the bare arm towards the seed's Ch. 6 numbers (docs/arm_statics.md).

Run: .venv/bin/python benchmarks/bench_bare_sections.py   (prints figures; no assertions)
"""

import os
import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from pamarm.arm import default_arm
from pamarm.arm.buckling import column_potential
from pamarm.arm.description import with_ossicles
from pamarm.arm.dynamics import SEED_PHYSICS, ArmModel
from pamarm.arm.experiments import SEED_SHRINK_SWEEP, with_confinement
from pamarm.arm.ossicles import ossicle_potential
from pamarm.arm.statics import P_MAX_GAUGE, PressureRamp
from pamarm.arm.workspace import bounded_region, combinations, planar_projection, workspace
from pamarm.pam.actuator import actuator_force

LOADS = (0.0, 0.25)

NO_DEADBAND = 0.0
"""Pa: the arm PAM's dead band of the comparison row (the preset's is 186.8 kPa, derived from
the Ch. 3 statements, docs/arm_statics.md)."""

STRONGER_TUBES = (150.0, 600.0)
"""pam_confinement values far above the Ch. 5 calibration (14), run to show how strong the
bare tubes would have to be for the Ch. 6 ratios; a diagnosis, not a fit."""

CAPACITIES = (0.45, 1.1)
"""kg: bare capacities at 30 deg that Ch. 5's loads allow beside the stated 500 g. Ch. 5
tested 0, 50, 110, 170, 250, 310, 390, 450, 1134 and 2268 g (its figure captions): 500 g
(Ch. 7) is no tested load, and 1134 g did not reach 30 deg without ossicles (Sec. 5.5)."""


@dataclass(frozen=True)
class Variant:
    """One row: the bare section's options (SubsegmentArm), a fixed pam_confinement (None:
    calibrated on Ch. 5 at `capacity`), the ramps' pressure ceiling."""

    name: str
    options: dict = field(default_factory=dict)
    confinement: float | None = None
    ceiling: float = P_MAX_GAUGE
    capacity: float = 0.5


POST_SLOPES = (20.0, 60.0)
"""N/m: post-buckling slopes of the folded tubes above the elastica's F_cr / (2 L0), as a
tube confined by its braid and its neighbours might have (the seed gives none)."""

CEILINGS = (414.0e3, 345.0e3, 276.0e3)
"""Pa: lower pressure ceilings of the Ch. 5 and Ch. 6 ramps (60, 50 and 40 psi). The seed
states no ceiling for its arm tests; 621 kPa (90 psi) is that of its PAM tests (Chs. 2-4)."""

WEAKEST_CONFINEMENT, STRONGEST_CONFINEMENT = 0.2, 1000.0
"""The pam_confinement range the Ch. 5 calibration searches (from a fifth of the free tube's
buckling load)."""

DEFAULT_CONFINEMENT = default_arm(1).sections[0].pam_confinement


class SubsegmentArm:
    """The arm with every bare section split into `segments` constant-curvature arcs, in
    the interface pamarm.arm.statics needs (potential, pam_forces, description, n_q, tip
    and angles). Ossicle sections stay one arc with the model's own stack and limit."""

    def __init__(self, arm, segments=1, tube_bending=False, bending_limit=False,
                 pam_deadband=None, post_slope=None):
        self.arm, self.segments = arm, segments
        self.counts = [1 if s.ossicles else segments for s in arm.sections]
        subs = []
        for section, count in zip(arm.sections, self.counts):
            for k in range(count):
                last = k == count - 1
                subs.append(section.replace(
                    rest_length=section.rest_length / count, mass=section.mass / count,
                    divider_mass=section.divider_mass if last else 0.0,
                    divider_length=section.divider_length if last else 0.0,
                    divider_centre_offset=section.divider_centre_offset if last else 0.0))
        self.description = arm.replace(sections=tuple(subs))
        base = ArmModel(self.description, slack=True, contact=True, buckling=False)
        pams = ArmModel(arm).pams
        if pam_deadband is not None:
            pams = [replace(pam, deadband_pressure=pam_deadband) for pam in pams]
        self.n_q = base.n_q
        q, m, P = base._q, ca.SX.sym("m"), ca.SX.sym("P", self.n_q)
        energy, forces, first = base.potential(q, m), [None] * self.n_q, 0
        self.first = []
        for section, count, pam in zip(arm.sections, self.counts, pams):
            self.first.append(first)
            if section.ossicles:
                for j in range(3):
                    forces[3 * first + j] = actuator_force(pam, section.rest_length
                                                           + q[3 * first + j], P[3 * first + j],
                                                           arm.pam_model)
                first += 1
                continue
            outer, inner = pam.outer_radius, pam.outer_radius - pam.bladder_thickness
            stiffness = pam.stress_intercepts[0] * 0.25 * np.pi * (outer ** 4 - inner ** 4)
            for j in range(3):
                parts = [3 * (first + k) + j for k in range(count)]
                energy = energy + column_potential(pam, sum(q[t] for t in parts),
                                                   section.pam_confinement, post_slope)
                for t in parts:
                    forces[t] = actuator_force(pam, section.rest_length + count * q[t], P[t],
                                               arm.pam_model)
            for k in range(count):
                bx, by = base._poses[first + k].bending
                if tube_bending:
                    energy = energy + sum(0.5 * stiffness * (bx * bx + by * by)
                                          / (section.rest_length / count + q[3 * (first + k) + j])
                                          for j in range(3))
                if bending_limit:
                    energy = energy + ossicle_potential(
                        bx * bx + by * by, section.ossicle_limit_angle,
                        section.ossicle_stiffness, section.ossicle_transition)
            first += count
        self.potential = ca.Function("V", [q, m], [energy])
        self.pam_forces = ca.Function("F", [q, P], [ca.vertcat(*forces)])
        self.tip_position = base.tip_position
        self.section_lengths = base.section_lengths
        angles = []
        for i, count in enumerate(self.counts):       # angle of each arc's end from its section's base
            start = base._poses[self.first[i]].base_rotation
            for k in range(count):
                local = ca.mtimes(start.T, base._poses[self.first[i] + k].rotation)
                angles.append(ca.acos(ca.fmin(ca.fmax(local[2, 2], -1.0), 1.0)))
        self.section_angles = ca.Function("angles", [q], [ca.vertcat(*angles, *angles)])

    def pressures(self, pam_pressures):
        """Gauge pressures of the 3 N PAMs on the 3 K N sub-segment coordinates."""
        out = np.zeros(self.n_q)
        for i, count in enumerate(self.counts):
            for k in range(count):
                out[3 * (self.first[i] + k):3 * (self.first[i] + k + 1)] = \
                    pam_pressures[3 * i:3 * i + 3]
        return out

    def section_end(self, i):
        """Index of the arc that ends section i (its angle is the section's angle)."""
        return self.first[i] + self.counts[i] - 1


def largest_angle(model, payload, ceiling=P_MAX_GAUGE):
    """Largest angle of a one-section arm as PAM 1 is ramped 0-ceiling in 28 steps."""
    ramp, best = PressureRamp(model, payload), 0.0
    for level in np.linspace(0.0, ceiling, 28)[1:]:
        solution = ramp.advance(model.pressures([level, 0.0, 0.0]))
        if solution.converged:
            best = max(best, float(solution.theta[model.section_end(0)]))
    return best


def tip_points(model, payload, n_steps=8, ceiling=P_MAX_GAUGE):
    """Tip points of the 27 one-active-PAM motions ramped to ceiling, distal first
    (pamarm.arm.workspace)."""
    points, failures = [], 0
    for combination in combinations(model.arm.n_sections):
        ramp = PressureRamp(model, payload)
        points.append(ramp.tip())
        pressures = np.zeros(3 * model.arm.n_sections)
        for section in reversed(range(model.arm.n_sections)):
            for level in np.linspace(ceiling / n_steps, ceiling, n_steps):
                pressures[3 * section + combination[section]] = level
                solution = ramp.advance(model.pressures(pressures))
                failures += not solution.converged
                points.append(solution.tip)
    return planar_projection(np.array(points), model.arm.gravity), failures


def calibrated(options, ceiling=P_MAX_GAUGE, capacity=0.5):
    """pam_confinement at which the variant's bare section reaches 30 deg with `capacity` (kg;
    the seed's 500 g)."""
    bare = with_ossicles(default_arm(1), False)

    def excess(log_c):
        model = SubsegmentArm(with_confinement(bare, float(np.exp(log_c))), **options)
        return largest_angle(model, capacity, ceiling) - np.radians(30.0)

    low, high = np.log(WEAKEST_CONFINEMENT), np.log(STRONGEST_CONFINEMENT)
    if excess(low) > 0.0 or excess(high) < 0.0:
        return float("nan")
    return float(np.exp(brentq(excess, low, high, xtol=1e-3)))


def checks():
    """K = 1 equals ArmModel (seed physics) with and without ossicles; K equal arcs compose
    the constant-curvature arc."""
    rng = np.random.default_rng(4)
    q, P = rng.uniform(-0.03, 0.01, 9), rng.uniform(0.0, 621e3, 9)
    gaps = []
    for ossicles in (False, True):
        arm = with_ossicles(default_arm(3), ossicles).replace(payload_mass=0.1)
        own, reference = SubsegmentArm(arm), ArmModel(arm, **SEED_PHYSICS)
        gaps.append(max(abs(float(own.potential(q, 0.1)) - float(reference.potential(q, 0.1))),
                        np.max(np.abs(np.asarray(own.pam_forces(q, P))
                                      - np.asarray(reference.pam_forces(q, P))))))
    bare = with_ossicles(default_arm(3), False)
    split = SubsegmentArm(bare, segments=2)
    q_split = np.concatenate([np.tile(q[3 * i:3 * i + 3] / 2.0, 2) for i in range(3)])
    tip_gap = np.max(np.abs(np.asarray(split.tip_position(q_split))
                            - np.asarray(ArmModel(bare).tip_position(q))))
    print(f"checks: K = 1 against ArmModel (potential J, forces N): bare {gaps[0]:.1e}, "
          f"ossicles {gaps[1]:.1e}; two equal arcs against one arc: tip {tip_gap:.1e} m")


def distal_stage(payload=0.25):
    """Both arms after the distal PAM 1 is ramped to 621 kPa (the first stage of motion
    1-1-1) with the payload: section angles, the distal section's length, the tip's
    distance from the base axis."""
    for ossicles in (True, False):
        model = ArmModel(with_ossicles(default_arm(3), ossicles), **SEED_PHYSICS)
        ramp, pressures = PressureRamp(model, payload), np.zeros(9)
        for level in np.linspace(P_MAX_GAUGE / 8, P_MAX_GAUGE, 8):
            pressures[6] = level
            solution = ramp.advance(pressures)
        print(f"{payload * 1e3:g} g, distal PAM 1 at 621 kPa, ossicles {ossicles}: angles "
              f"{', '.join(f'{a:.1f}' for a in np.degrees(solution.theta))} deg, distal h "
              f"{solution.h[2] * 100:.1f} cm (rest 27), tip {np.hypot(*solution.tip[:2]) * 100:.1f} "
              f"cm off the base axis")


def main():
    print(f"load average {os.getloadavg()[0]:.1f} (2 cores)")
    checks()
    distal_stage()
    start = time.perf_counter()
    braced = ArmModel(default_arm(3), **SEED_PHYSICS)
    braced_points = {load: workspace(braced, load).planar for load in LOADS}
    print("ossicle arm areas (cm^2): " + ", ".join(
        f"{load * 1e3:g} g {bounded_region(braced_points[load]).area * 1e4:.0f}"
        for load in LOADS))
    variants = [Variant("baseline"), Variant("bending limit", {"bending_limit": True}),
                Variant("tube bending", {"tube_bending": True}),
                Variant("2 sub-segments + tube bending", {"segments": 2, "tube_bending": True}),
                Variant("3 sub-segments + tube bending", {"segments": 3, "tube_bending": True}),
                Variant("no dead band (P_DB = 0, both arms)", {"pam_deadband": NO_DEADBAND})]
    variants += [Variant(f"calibrated at {load * 1e3:g} g (Ch. 5 tested 450 g and 1134 g)",
                         capacity=load) for load in CAPACITIES]
    variants += [Variant(f"post-buckling slope {slope:g} N/m (the elastica's: 4.6 N/m at c = 14)",
                         {"post_slope": slope}) for slope in POST_SLOPES]
    variants += [Variant(f"ramps to {ceiling / 1e3:g} kPa in Ch. 5 and Ch. 6 (the seed gives no "
                         "ceiling)", ceiling=ceiling) for ceiling in CEILINGS]
    variants += [Variant(f"baseline at c = {c:g} (not Ch. 5: what Ch. 6 would take)",
                         confinement=c) for c in STRONGER_TUBES]
    variants += [Variant(f"bending limit at c = {STRONGER_TUBES[-1]:g} (not Ch. 5)",
                         {"bending_limit": True}, confinement=STRONGER_TUBES[-1])]
    print(f"variant | bare 500 g at the default c = {DEFAULT_CONFINEMENT:g} (deg) | c (Ch. 5) | bare 0 / 500 / 1134 g (deg) | bare area 0 / 250 g (cm^2) | "
          "ratio unloaded (sweep mean) | ratio 0 g, 250 g (s = 0.091) | unconverged")
    for variant in variants:
        name, options, ceiling = variant.name, variant.options, variant.ceiling
        confinement = calibrated(options, ceiling, variant.capacity) \
            if variant.confinement is None else variant.confinement
        if np.isnan(confinement):
            ends = [np.degrees(largest_angle(SubsegmentArm(with_confinement(
                with_ossicles(default_arm(1), False), c), **options), 0.5, ceiling))
                for c in (WEAKEST_CONFINEMENT, STRONGEST_CONFINEMENT)]
            print(f"{name} | no c gives Ch. 5: 500 g reaches {ends[0]:.1f} deg at c = "
                  f"{WEAKEST_CONFINEMENT:g}, {ends[1]:.1f} deg at c = {STRONGEST_CONFINEMENT:g}",
                  flush=True)
            continue
        one = SubsegmentArm(with_confinement(with_ossicles(default_arm(1), False), confinement),
                            **options)
        angles = [np.degrees(largest_angle(one, load, ceiling)) for load in (0.0, 0.5, 1.134)]
        default = np.degrees(largest_angle(SubsegmentArm(with_ossicles(default_arm(1), False),
                                                         **options), 0.5, ceiling))
        three = SubsegmentArm(with_confinement(with_ossicles(default_arm(3), False),
                                               confinement), **options)
        bare, failures = {}, 0
        if "pam_deadband" in options:
            own = SubsegmentArm(default_arm(3), pam_deadband=options["pam_deadband"])
            ossicle = {load: tip_points(own, load)[0] for load in LOADS}
        elif ceiling != P_MAX_GAUGE:
            ossicle = {load: tip_points(SubsegmentArm(default_arm(3)), load, ceiling=ceiling)[0]
                       for load in LOADS}
        else:
            ossicle = braced_points
        for load in LOADS:
            bare[load], failed = tip_points(three, load, ceiling=ceiling)
            failures += failed
        areas = {load: bounded_region(bare[load]).area for load in LOADS}
        ratios = {load: bounded_region(ossicle[load]).area / areas[load] for load in LOADS}
        sweep = np.mean([bounded_region(ossicle[0.0], s).area / bounded_region(bare[0.0], s).area
                         for s in SEED_SHRINK_SWEEP])
        print(f"{name} | {default:.1f} | {confinement:.3g} | {angles[0]:.1f} / {angles[1]:.1f} / {angles[2]:.1f}"
              f" | {areas[0.0] * 1e4:.0f} / {areas[0.25] * 1e4:.0f} | {sweep:.3g} | "
              f"{ratios[0.0]:.3g}, {ratios[0.25]:.3g} | {failures}", flush=True)
    print(f"seed: ratio unloaded 1.15 (sweep mean), 2.6 at 250 g; {time.perf_counter() - start:.0f} s, "
          f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
