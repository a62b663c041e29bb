within PAMArm.PAM.Functions;
function smoothRamp "max(x, 0) with a C2 corner on [0, width]: the dead band (Seed Eq. 2.3) and the slack braid"
  input Real x "Argument";
  input Real width "Width of the transition above 0 (unit of x)";
  output Real y "0 for x <= 0, x for x >= width";
protected
  Real u "Position in the transition, 0..1";
algorithm
  u := x/width;
  y := if x <= 0 then 0 else if x >= width then x else width*u^3*(6 - 8*u + 3*u*u);
  annotation(Documentation(info="<html><p>On [0, width] the quintic u^3 (6 - 8u + 3u^2)
width joins 0 and x with matching value, slope and curvature; monotone, never above x,
positive for x &gt; 0. Used for the corrected pressure P' = max(P - P_DB, 0) (seed Sec.
2.2.1) and for the slack braid of PartialPAM. Mirrors pamarm.numeric.smooth_ramp.</p></html>"));
end smoothRamp;
