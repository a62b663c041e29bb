within PAMArm.PAM;
package Functions "Scalar functions of the PAM force laws"
  annotation(Documentation(info="<html><p>Smooth ramps (dead band, Seed Eq. 2.3; slack braid; length range) and the
integrands of the Mooney-Rivlin wall (Seed Eqs. 4.12-4.20).</p></html>"));
end Functions;
