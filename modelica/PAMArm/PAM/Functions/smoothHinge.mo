within PAMArm.PAM.Functions;
function smoothHinge "max(x, 0) smoothed with a slope rising monotonically from 0 to 1 (C2)"
  input Real x "Argument";
  input Real width "Width of the transition above 0 (unit of x)";
  output Real y "0 for x <= 0, x - width/2 for x >= width";
protected
  Real u "Position in the transition, 0..1";
algorithm
  u := x/width;
  y := if x <= 0 then 0 else if x >= width then x - 0.5*width else width*u^3*(1 - 0.5*u);
  annotation(Documentation(info="<html><p>Its slope never exceeds 1, so L - smoothHinge(L - b, w)
is a monotone clamp of L at b + w/2 (the length range of PartialPAM). Mirrors
pamarm.numeric.smooth_hinge.</p></html>"));
end smoothHinge;
