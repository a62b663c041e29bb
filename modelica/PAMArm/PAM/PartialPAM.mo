within PAMArm.PAM;
partial model PartialPAM "Braid geometry, flanges and pneumatic port shared by every PAM force model"
  import PAMArm.Units;
  constant Real pi = PAMArm.Constants.pi "Circle constant";
  parameter Units.Length L0 = 0.27 "Rest length (PamParameters.rest_length)";
  parameter Units.Length R0 = 0.005 "Outer radius at rest (outer_radius)";
  parameter Units.Length t0 = 0.00081 "Bladder thickness at rest (bladder_thickness)";
  parameter Units.Angle theta0 = 1.169370599 "Braid angle at rest from the plane perpendicular to the axis (braid_angle)";
  parameter Units.AbsolutePressure p_atm = PAMArm.Constants.p_atm "Atmospheric pressure";
  parameter Boolean slack = true "The braid cannot push (false: the law extrapolated past free contraction)";
  constant Real range_margin = 0.05 "Fraction of the way from each bore limit to L0 left outside the clamp (pamarm.pam.actuator.RANGE_MARGIN)";
  constant Real range_blend = 0.05 "Fraction of that way over which the clamp blends (RANGE_BLEND)";
  constant Real p_stop(unit="Pa") = 1e6 "Pressure whose Gaylord slope at L0 is the stop stiffness (STOP_PRESSURE)";
  constant Real slack_width(unit="N") = 1.0 "Force over which a slack braid blends into the law (SLACK_WIDTH)";
  Units.Length B "Braid fibre length B = L0/sin(theta0) (Seed Eqs. 2.6, 3.6)";
  Real N(unit="1") "Turns of one braid fibre N = B cos(theta0)/(2 pi R0) (Seed Eq. 3.7)";
  Units.Volume V_B "Bladder volume pi L0 (2 R0 t0 - t0^2) (Seed Eq. 2.7)";
  Real phi_bore(unit="rad") "Angle of the closed-form roots of L^3 - B^2 L + 4 pi N^2 V_B = 0";
  Units.Length L_min "Length where the bore closes, contracted (pamarm.pam.geometry.bore_limits)";
  Units.Length L_max "Length where the bore closes, extended";
  Units.Length w_a "Blend width of the clamp at the short end";
  Units.Length w_b "Blend width of the clamp at the long end";
  Units.Length a "Short end of the clamp: the law is used unchanged on [a + w_a, b]";
  Units.Length b "Long end of the clamp";
  Real k_stop(unit="N/m") "Stiffness of the stop past the range, 6 p_stop L0/(4 pi N^2)";
  Real s(unit="1") "+1 contractile braid (theta0 above 35.26 deg), -1 extensile";
  PAMArm.Interfaces.Flange flange_a "Fixed end (the PAM pulls it towards flange_b)";
  PAMArm.Interfaces.Flange flange_b "Moving end";
  PAMArm.Interfaces.PneumaticPort port "Air inlet (absolute pressure)";
  Units.Length L "Length L = flange_b.s - flange_a.s";
  Units.Pressure P "Gauge pressure P = port.p - p_atm";
  Units.Length Lc "Length at which the law is evaluated: L inside its range, clamped (C2) outside";
  Units.Length R "Outer radius R = sqrt(B^2 - Lc^2)/(2 pi N) (Seed Eq. 3.8)";
  Units.Volume V "Internal gas volume pi Lc R^2 - V_B (Seed Eq. 3.10)";
  Units.Force F_law "The force law's tension at Lc (set by each PAM model)";
  Units.Force F_ext "F_law plus the linear stop k_stop (L - Lc)";
  Units.Force F "Tension (positive pulls the flanges together): F_ext with a slack braid";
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
  k_stop = 6*p_stop*L0/(4*pi*N*N);
  s = if theta0 > asin(1/sqrt(3)) then 1 else -1;
  L = flange_b.s - flange_a.s;
  P = port.p - p_atm;
  Lc = L + PAMArm.PAM.Functions.smoothHinge(a + w_a - L, w_a) - PAMArm.PAM.Functions.smoothHinge(L - b, w_b);
  R = sqrt(B*B - Lc*Lc)/(2*pi*N);
  V = pi*Lc*R*R - V_B;
  F_ext = F_law + k_stop*(L - Lc);
  F = if slack then s*PAMArm.PAM.Functions.smoothRamp(s*F_ext, slack_width) else F_ext;
  port.m_flow = 0;
  flange_b.f = F;
  flange_a.f = -F;
  annotation(Documentation(info="<html><p>Geometry of an inextensible braid over an
incompressible bladder (seed Ch. 2-3). The braid angle theta(L) follows sin(theta) = L/B
(Seed Eq. 2.6). The law (F_law, each PAM model) is evaluated at Lc, which equals L between
the bore limits (less a margin) and is clamped smoothly outside; past the clamp a linear
stop continues the force, so the model is defined at every length. The braid is slack
past free contraction: a contractile PAM cannot push, an extensile one cannot pull
(F = s smoothRamp(s F_ext)); slack = false keeps the law's extrapolation (the arm models of
pamarm.arm.dynamics.ArmModel(slack=False)). Mirrors pamarm.pam.actuator.actuator_force and
extended_force. The flange forces follow the convention of a Modelica.Mechanics
spring: flange_b.f = F, flange_a.f = -F with F the tension.</p></html>"));
end PartialPAM;
