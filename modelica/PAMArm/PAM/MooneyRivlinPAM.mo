within PAMArm.PAM;
model MooneyRivlinPAM "PAM with a thick-walled Mooney-Rivlin bladder (Seed Eqs. 4.3-4.26)"
  extends PAMArm.PAM.PartialPAM;
  import PAMArm.Units;
  import PAMArm.PAM.Functions.wallIntegrand;
  import PAMArm.PAM.Functions.wallAxialTerm;
  parameter Units.Stress c10 = 172000 "Mooney-Rivlin C10 (Seed Eq. 4.11)";
  parameter Units.Stress c01 = 127000 "Mooney-Rivlin C01 (Seed Eq. 4.11)";
  constant Real x1 = -0.9602898564975362 "Gauss-Legendre node 1 on [-1, 1]";
  constant Real w1 = 0.10122853629037706 "Gauss-Legendre weight 1";
  constant Real x2 = -0.7966664774136267 "Gauss-Legendre node 2 on [-1, 1]";
  constant Real w2 = 0.22238103445337443 "Gauss-Legendre weight 2";
  constant Real x3 = -0.525532409916329 "Gauss-Legendre node 3 on [-1, 1]";
  constant Real w3 = 0.3137066458778869 "Gauss-Legendre weight 3";
  constant Real x4 = -0.18343464249564978 "Gauss-Legendre node 4 on [-1, 1]";
  constant Real w4 = 0.36268378337836166 "Gauss-Legendre weight 4";
  constant Real x5 = 0.18343464249564978 "Gauss-Legendre node 5 on [-1, 1]";
  constant Real w5 = 0.36268378337836166 "Gauss-Legendre weight 5";
  constant Real x6 = 0.525532409916329 "Gauss-Legendre node 6 on [-1, 1]";
  constant Real w6 = 0.3137066458778869 "Gauss-Legendre weight 6";
  constant Real x7 = 0.7966664774136267 "Gauss-Legendre node 7 on [-1, 1]";
  constant Real w7 = 0.22238103445337443 "Gauss-Legendre weight 7";
  constant Real x8 = 0.9602898564975362 "Gauss-Legendre node 8 on [-1, 1]";
  constant Real w8 = 0.10122853629037706 "Gauss-Legendre weight 8";
  Real lambda(unit="1") "Axial stretch Lc/L0 (Seed Eq. 4.3, at the clamped length of PartialPAM)";
  Units.Length r "Inner bladder radius sqrt(R^2 - V_B/(pi Lc)) (Seed Eq. 4.25, text)";
  Units.Area C_r "Incompressibility constant r^2 - (R0 - t0)^2/lambda (Seed Eq. 4.7)";
  Units.Length half "Half wall thickness (R - r)/2 of the quadrature map";
  Units.Length a1 "Wall radius at node 1";
  Real g1(unit="Pa/m") "Integrand of Seed Eq. 4.16 at node 1";
  Units.Stress d1 "sigma_z - sigma_a at node 1";
  Units.Length a2 "Wall radius at node 2";
  Real g2(unit="Pa/m") "Integrand of Seed Eq. 4.16 at node 2";
  Units.Stress d2 "sigma_z - sigma_a at node 2";
  Units.Length a3 "Wall radius at node 3";
  Real g3(unit="Pa/m") "Integrand of Seed Eq. 4.16 at node 3";
  Units.Stress d3 "sigma_z - sigma_a at node 3";
  Units.Length a4 "Wall radius at node 4";
  Real g4(unit="Pa/m") "Integrand of Seed Eq. 4.16 at node 4";
  Units.Stress d4 "sigma_z - sigma_a at node 4";
  Units.Length a5 "Wall radius at node 5";
  Real g5(unit="Pa/m") "Integrand of Seed Eq. 4.16 at node 5";
  Units.Stress d5 "sigma_z - sigma_a at node 5";
  Units.Length a6 "Wall radius at node 6";
  Real g6(unit="Pa/m") "Integrand of Seed Eq. 4.16 at node 6";
  Units.Stress d6 "sigma_z - sigma_a at node 6";
  Units.Length a7 "Wall radius at node 7";
  Real g7(unit="Pa/m") "Integrand of Seed Eq. 4.16 at node 7";
  Units.Stress d7 "sigma_z - sigma_a at node 7";
  Units.Length a8 "Wall radius at node 8";
  Real g8(unit="Pa/m") "Integrand of Seed Eq. 4.16 at node 8";
  Units.Stress d8 "sigma_z - sigma_a at node 8";
  Units.Stress int_g "Integral of g over r..R (Seed Eq. 4.16)";
  Real int_a2_g(unit="N/m") "Integral of a^2 g over r..R";
  Real int_a_d(unit="N/m") "Integral of a (sigma_z - sigma_a) over r..R";
  Units.Stress sigma_outer "Radial stress at the braid sigma_a(R) (Seed Eq. 4.17)";
  Real F_phi(unit="N") "Hoop wall force Lc int sigma_phi da (Seed Eq. 4.21)";
  Units.Force F_z "Axial wall force int 2 pi a sigma_z da (Seed Eq. 4.22 with sigma_z)";
equation
  lambda = Lc/L0;
  r = sqrt(R*R - V_B/(pi*Lc));
  C_r = r*r - (R0 - t0)^2/lambda;
  half = 0.5*(R - r);
  a1 = r + half*(x1 + 1);
  g1 = wallIntegrand(lambda, C_r, a1, c10, c01);
  d1 = wallAxialTerm(lambda, C_r, a1, c10, c01);
  a2 = r + half*(x2 + 1);
  g2 = wallIntegrand(lambda, C_r, a2, c10, c01);
  d2 = wallAxialTerm(lambda, C_r, a2, c10, c01);
  a3 = r + half*(x3 + 1);
  g3 = wallIntegrand(lambda, C_r, a3, c10, c01);
  d3 = wallAxialTerm(lambda, C_r, a3, c10, c01);
  a4 = r + half*(x4 + 1);
  g4 = wallIntegrand(lambda, C_r, a4, c10, c01);
  d4 = wallAxialTerm(lambda, C_r, a4, c10, c01);
  a5 = r + half*(x5 + 1);
  g5 = wallIntegrand(lambda, C_r, a5, c10, c01);
  d5 = wallAxialTerm(lambda, C_r, a5, c10, c01);
  a6 = r + half*(x6 + 1);
  g6 = wallIntegrand(lambda, C_r, a6, c10, c01);
  d6 = wallAxialTerm(lambda, C_r, a6, c10, c01);
  a7 = r + half*(x7 + 1);
  g7 = wallIntegrand(lambda, C_r, a7, c10, c01);
  d7 = wallAxialTerm(lambda, C_r, a7, c10, c01);
  a8 = r + half*(x8 + 1);
  g8 = wallIntegrand(lambda, C_r, a8, c10, c01);
  d8 = wallAxialTerm(lambda, C_r, a8, c10, c01);
  int_g = half*(w1*g1 + w2*g2 + w3*g3 + w4*g4 + w5*g5 + w6*g6 + w7*g7 + w8*g8);
  int_a2_g = half*(w1*a1*a1*g1 + w2*a2*a2*g2 + w3*a3*a3*g3 + w4*a4*a4*g4 + w5*a5*a5*g5 + w6*a6*a6*g6 + w7*a7*a7*g7 + w8*a8*a8*g8);
  int_a_d = half*(w1*a1*d1 + w2*a2*d2 + w3*a3*d3 + w4*a4*d4 + w5*a5*d5 + w6*a6*d6 + w7*a7*d7 + w8*a8*d8);
  sigma_outer = -P + int_g;
  F_phi = Lc*(R*sigma_outer + P*r);
  F_z = pi*(R*R*sigma_outer + r*r*P) - pi*int_a2_g + 2*pi*int_a_d;
  F_law = F_z - P*pi*r*r + (P*r*Lc*Lc - F_phi*Lc)/(2*pi*N*N*R);
  annotation(Documentation(info="<html><p>The bladder (rest radii R0 - t0 .. R0) is
stretched by lambda = L/L0 (Seed Eq. 4.3); incompressibility maps a rest radius A to
a^2 = A^2/lambda + C_r (Seed Eq. 4.7). Equilibrium d(a sigma_a)/da = sigma_phi gives
F_phi = L (R sigma_a(R) + P r), and integration by parts gives the axial force from single
integrals; the axial force integrates sigma_z (DESIGN slip 4). C_r changes sign with the
stretch, so the closed forms II_1..II_6 (which use sqrt(C_r)) are replaced by an 8-node
Gauss-Legendre rule over r &lt;= a &lt;= R (DESIGN slip 10), written out with scalar
equations. F = F_z - P pi r^2 + (P r L^2 - F_phi L)/(2 pi N^2 R) (Seed Eq. 4.26, from
Eqs. 4.23-4.25). Gauge pressure without a dead band. Mirrors
pamarm.pam.mooney_rivlin.mooney_rivlin_force.</p></html>"));
end MooneyRivlinPAM;
