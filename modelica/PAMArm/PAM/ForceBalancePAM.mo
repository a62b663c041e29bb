within PAMArm.PAM;
model ForceBalancePAM "PAM force balance with a polynomial bladder law (Seed Eqs. 2.3-2.12, 3.2, 5.1)"
  extends PAMArm.PAM.PartialPAM;
  import PAMArm.Units;
  parameter Units.Pressure P_DB = 186800 "Dead-band pressure (deadband_pressure, Seed Eq. 2.3; the arm PAM's, derived from the seed's Ch. 3 statements)";
  parameter Units.Pressure deadband_width = 1e3 "Width of the smooth dead-band transition of P'";
  parameter Boolean thickness_term = false "Include the non-constant-thickness pressure term of Seed Eq. 2.4 (false = Eq. 3.2 form)";
  parameter Units.Stress E1I = 1305000 "Bladder law intercept, power 1 (stress_intercepts[1], Seed Eq. 2.12)";
  parameter Units.Stress E2I = 0 "Intercept, power 2";
  parameter Units.Stress E3I = 602000 "Intercept, power 3";
  parameter Units.Stress E4I = 0 "Intercept, power 4";
  parameter Units.Stress E5I = 0 "Intercept, power 5";
  parameter Units.PressureSlope E1S = 0.0097 "Bladder law pressure slope, power 1 (stress_slopes[1])";
  parameter Units.PressureSlope E2S = 0 "Slope, power 2";
  parameter Units.PressureSlope E3S = 1.12 "Slope, power 3";
  parameter Units.PressureSlope E4S = 0 "Slope, power 4";
  parameter Units.PressureSlope E5S = 0 "Slope, power 5";
  Units.Pressure P_corr "Corrected pressure P' = P - P_DB above the dead band (Seed Eq. 2.3)";
  Units.Length t "Bladder thickness t = R - sqrt(R^2 - V_B/(pi Lc)) (Seed Eq. 3.9)";
  Real eps_z(unit="1") "Axial strain Lc/L0 - 1 (Seed Eqs. 2.10, 3.4)";
  Real eps_c(unit="1") "Circumferential strain (R - t/2)/(R0 - t0/2) - 1 (Seed Eq. 2.11)";
  Units.Stress sigma_z "Axial bladder stress (Seed Eq. 2.12)";
  Units.Stress sigma_c "Circumferential bladder stress (Seed Eq. 2.12)";
  Units.Area hoop_lever "t Lc^2/(2 pi R N^2)";
equation
  P_corr = PAMArm.PAM.Functions.smoothRamp(P - P_DB, deadband_width);
  t = R - sqrt(R*R - V_B/(pi*Lc));
  eps_z = Lc/L0 - 1;
  eps_c = (R - 0.5*t)/(R0 - 0.5*t0) - 1;
  sigma_z = (E1I + E1S*P)*eps_z + (E2I + E2S*P)*eps_z^2 + (E3I + E3S*P)*eps_z^3
          + (E4I + E4S*P)*eps_z^4 + (E5I + E5S*P)*eps_z^5;
  sigma_c = (E1I + E1S*P)*eps_c + (E2I + E2S*P)*eps_c^2 + (E3I + E3S*P)*eps_c^3
          + (E4I + E4S*P)*eps_c^4 + (E5I + E5S*P)*eps_c^5;
  hoop_lever = t*Lc*Lc/(2*pi*R*N*N);
  F_law = P_corr*(3*Lc*Lc - B*B)/(4*pi*N*N)
    + (if thickness_term then P_corr*(V_B/Lc - hoop_lever) else 0)
    + sigma_z*V_B/Lc - sigma_c*hoop_lever;
  annotation(Documentation(info="<html><p>F = P'(3L^2 - B^2)/(4 pi N^2)
+ P'(V_B/L - t L^2/(2 pi R N^2)) + sigma_z V_B/L - sigma_c t L^2/(2 pi R N^2) (Seed Eq. 2.4);
without the second term when thickness_term = false (Seed Eqs. 3.2, 5.1; the seed's Table
3.2 bladder parameters were identified with that form, DESIGN slip 8). The stresses follow
sigma = sum_i (E_iI + E_iS P) eps^i (Seed Eq. 2.12) with the gauge pressure P; the pressure
terms use the corrected pressure P' of Seed Eq. 2.3. The law is taken at the clamped
length Lc of PartialPAM. Mirrors
pamarm.pam.force_balance.force_balance_force.</p></html>"));
end ForceBalancePAM;
