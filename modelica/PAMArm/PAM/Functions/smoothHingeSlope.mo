within PAMArm.PAM.Functions;
function smoothHingeSlope "Derivative of smoothHinge(x, width) with respect to x"
  input Real x "Argument";
  input Real width "Width of the transition above 0 (unit of x)";
  output Real y "0 for x <= 0, 1 for x >= width, 3 u^2 - 2 u^3 between (u = x/width)";
protected
  Real u "Position in the transition, 0..1";
algorithm
  u := x/width;
  y := if x <= 0 then 0 else if x >= width then 1 else u^2*(3 - 2*u);
  annotation(Documentation(info="<html><p>The slope of smoothHinge, for the analytic volume
rate of PAMArm.Pneumatics.Chamber. Mirrors the derivative of pamarm.numeric.smooth_hinge.</p></html>"));
end smoothHingeSlope;
