within PAMArm.PAM;
model GaylordPAM "PAM after Gaylord: braid and pressure only, no bladder (Seed Eq. 1.1)"
  extends PAMArm.PAM.PartialPAM;
  import PAMArm.Units;
equation
  F_law = P*(3*Lc*Lc - B*B)/(4*pi*N*N);
  annotation(Documentation(info="<html><p>F = P (3 L^2 - B^2)/(4 pi N^2) (Seed Eq. 1.1);
at rest it is the blocked force P pi D0^2 (3 sin^2 theta0 - 1)/(4 cos^2 theta0) (Seed
Eq. 3.1), zero at the neutral braid angle 35.26 deg. Mirrors
pamarm.pam.gaylord.gaylord_force.</p></html>"));
end GaylordPAM;
