within PAMArm.Components;
model PamMooneyRivlin "PAM force interface (MooneyRivlin model): inputs L, p (absolute); outputs F, V, theta, contraction"
  input Real L(unit="m") "PAM length";
  input Real p(unit="Pa") "Absolute pressure in the PAM";
  output Real F(unit="N") "Tension (positive pulls)";
  output Real V(unit="m3") "Internal gas volume";
  output Real theta(unit="rad") "Braid angle, sin(theta) = L/B (Seed Eq. 2.6)";
  output Real contraction(unit="1") "Contraction 1 - L/L0";
  PAMArm.PAM.MooneyRivlinPAM pam;
  PAMArm.Sources.Fixed fixed;
  PAMArm.Sources.Position length;
  PAMArm.Sources.PressureSource pressure;
equation
  length.s_in = L;
  pressure.p_in = p;
  connect(fixed.flange, pam.flange_a);
  connect(length.flange, pam.flange_b);
  connect(pressure.port, pam.port);
  F = pam.F;
  V = pam.V_int;
  theta = asin(pam.L/pam.B);
  contraction = 1 - pam.L/pam.L0;
end PamMooneyRivlin;
