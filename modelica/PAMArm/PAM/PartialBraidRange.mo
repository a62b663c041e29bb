within PAMArm.PAM;
partial model PartialBraidRange "Braid geometry of a PAM, the length range where its laws are used unchanged, its gas volume at every length"
  import PAMArm.Units;
  constant Real pi = PAMArm.Constants.pi "Circle constant";
  parameter Units.Length L0 = 0.27 "Rest length (PamParameters.rest_length)";
  parameter Units.Length R0 = 0.005 "Outer radius at rest (outer_radius)";
  parameter Units.Length t0 = 0.00081 "Bladder thickness at rest (bladder_thickness)";
  parameter Units.Angle theta0 = 1.169370599 "Braid angle at rest from the plane perpendicular to the axis (braid_angle)";
  constant Real range_margin = 0.05 "Fraction of the way from each bore limit to L0 left outside the clamp (pamarm.pam.actuator.RANGE_MARGIN)";
  constant Real range_blend = 0.05 "Fraction of that way over which the clamp blends (RANGE_BLEND)";
  Units.Length B "Braid fibre length B = L0/sin(theta0) (Seed Eqs. 2.6, 3.6)";
  Real N(unit="1") "Turns of one braid fibre N = B cos(theta0)/(2 pi R0) (Seed Eq. 3.7)";
  Units.Volume V_B "Bladder volume pi L0 (2 R0 t0 - t0^2) (Seed Eq. 2.7)";
  Real phi_bore(unit="rad") "Angle of the closed-form roots of L^3 - B^2 L + 4 pi N^2 V_B = 0";
  Units.Length L_min "Length where the bore closes, contracted (pamarm.pam.geometry.bore_limits)";
  Units.Length L_max "Length where the bore closes, extended";
  Units.Length w_a "Blend width of the clamp at the short end";
  Units.Length w_b "Blend width of the clamp at the long end";
  Units.Length a "Short end of the clamp: the laws are used unchanged on [a + w_a, b]";
  Units.Length b "Long end of the clamp";
  Units.Length L_geo "The PAM length the clamp and the volume are taken at (set by the model to its L)";
  Units.Length e_a "Length past the short end of the range, smoothHinge(a + w_a - L, w_a)";
  Units.Length e_b "Length past the long end of the range, smoothHinge(L - b, w_b)";
  Units.Length Lc "Length at which the laws are evaluated: L + e_a - e_b (L on the range, clamped (C2) outside)";
  Real k_a(unit="1/m") "Relative volume slope |dV_int/dL|/V_int at a + w_a";
  Real k_b(unit="1/m") "Relative volume slope |dV_int/dL|/V_int at b";
  Real D(unit="1") "Volume continuation divisor 1 + k_a e_a + k_b e_b (1 on the range)";
  Units.Volume V_int "Internal gas volume (Lc (B^2 - Lc^2)/(4 pi N^2) - V_B)/D (Seed Eq. 3.10 on the range)";
  Real dV_dL(unit="m2") "dV_int/dL ((B^2 - 3 L^2)/(4 pi N^2) on the range)";
equation
  B = L0/sin(theta0);
  N = B*cos(theta0)/(2*pi*R0);
  V_B = pi*L0*(2*R0*t0 - t0*t0);
  phi_bore = acos(-1.5*sqrt(3)*4*pi*N*N*V_B/(B*B*B));
  L_min = 2*B/sqrt(3)*cos(phi_bore/3 - 2*pi/3);
  L_max = 2*B/sqrt(3)*cos(phi_bore/3);
  w_a = range_blend*(L0 - L_min);
  w_b = range_blend*(L_max - L0);
  a = L_min + range_margin*(L0 - L_min);
  b = L_max - range_margin*(L_max - L0) - w_b;
  e_a = PAMArm.PAM.Functions.smoothHinge(a + w_a - L_geo, w_a);
  e_b = PAMArm.PAM.Functions.smoothHinge(L_geo - b, w_b);
  Lc = L_geo + e_a - e_b;
  k_a = abs(B*B - 3*(a + w_a)^2)/((a + w_a)*(B*B - (a + w_a)^2) - 4*pi*N*N*V_B);
  k_b = abs(B*B - 3*b^2)/(b*(B*B - b^2) - 4*pi*N*N*V_B);
  D = 1 + k_a*e_a + k_b*e_b;
  V_int = (Lc*(B*B - Lc*Lc)/(4*pi*N*N) - V_B)/D;
  dV_dL = (B*B - 3*Lc*Lc)/(4*pi*N*N)/D
      *(1 - PAMArm.PAM.Functions.smoothHingeSlope(a + w_a - L_geo, w_a)
         - PAMArm.PAM.Functions.smoothHingeSlope(L_geo - b, w_b))
    - V_int/D*(k_b*PAMArm.PAM.Functions.smoothHingeSlope(L_geo - b, w_b)
               - k_a*PAMArm.PAM.Functions.smoothHingeSlope(a + w_a - L_geo, w_a));
  annotation(Documentation(info="<html><p>An inextensible braid over an incompressible
bladder (seed Ch. 2-3): the bore closes where the gas volume L (B^2 - L^2)/(4 pi N^2) - V_B
(Seed Eq. 3.10) vanishes, at L_min and L_max (closed-form roots); the force law
(PartialPAM) and the gas volume are the seed's on [a + w_a, b] and continued outside it:
the law at the clamped length Lc, the volume V_int(Lc)/(1 + k_a e_a + k_b e_b), positive,
C2 and falling, so that no length gives NaN. Mirrors pamarm.pam.geometry.bore_limits,
pamarm.pam.actuator.law_range, clamped_length and actuator_volume.</p></html>"));
end PartialBraidRange;
