within PAMArm.PAM;
partial model PartialPAM "Braid geometry, flanges and pneumatic port shared by every PAM force model"
  extends PAMArm.PAM.PartialBraidRange;
  import PAMArm.Units;
  parameter Units.AbsolutePressure p_atm = PAMArm.Constants.p_atm "Atmospheric pressure";
  parameter Boolean slack = true "The braid cannot push (false: the law extrapolated past free contraction)";
  constant Real p_stop(unit="Pa") = 1e6 "Pressure whose Gaylord slope at L0 is the stop stiffness (STOP_PRESSURE)";
  constant Real slack_width(unit="N") = 1.0 "Force over which a slack braid blends into the law (SLACK_WIDTH)";
  Real k_stop(unit="N/m") "Stiffness of the stop past the range, 6 p_stop L0/(4 pi N^2)";
  Real s(unit="1") "+1 contractile braid (theta0 above 35.26 deg), -1 extensile";
  PAMArm.Interfaces.Flange flange_a "Fixed end (the PAM pulls it towards flange_b)";
  PAMArm.Interfaces.Flange flange_b "Moving end";
  PAMArm.Interfaces.PneumaticPort port "Air inlet (absolute pressure)";
  Units.Length L "Length L = flange_b.s - flange_a.s";
  Units.Pressure P "Gauge pressure P = port.p - p_atm";
  Units.Length R "Outer radius R = sqrt(B^2 - Lc^2)/(2 pi N) (Seed Eq. 3.8)";
  Units.Force F_law "The force law's tension at Lc (set by each PAM model)";
  Units.Force F_ext "F_law plus the linear stop k_stop (L - Lc)";
  Units.Force F "Tension (positive pulls the flanges together): F_ext with a slack braid";
equation
  k_stop = 6*p_stop*L0/(4*pi*N*N);
  s = if theta0 > asin(1/sqrt(3)) then 1 else -1;
  L = flange_b.s - flange_a.s;
  P = port.p - p_atm;
  L_geo = L;
  R = sqrt(B*B - Lc*Lc)/(2*pi*N);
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
