within PAMArm.Pneumatics;
model Chamber "Gas in a PAM (+ tubing + dead volume): polytropic pressure dynamics"
  extends PAMArm.PAM.PartialBraidRange;
  import PAMArm.Units;
  constant Real R_air = PAMArm.Constants.R_air "Specific gas constant of air";
  parameter Boolean rigid = false "true: a rigid volume (tubing + dead volume only, no PAM)";
  parameter Real n(unit="1") = 1 "Polytropic exponent (1 isothermal .. 1.4 adiabatic)";
  parameter Units.Temperature T = PAMArm.Constants.T_room "Gas temperature";
  parameter Units.Volume V_tubing = 0 "Tubing volume";
  parameter Units.Volume V_dead = 0 "Dead volume of fittings";
  parameter Units.AbsolutePressure p_start = PAMArm.Constants.p_atm "Initial absolute pressure";
  input Units.Length L "PAM length (ignored for a rigid chamber)";
  input Units.Velocity L_dot "PAM length rate";
  PAMArm.Interfaces.PneumaticPort port "Air inlet";
  Units.AbsolutePressure pressure(start=p_start, fixed=true) "Chamber absolute pressure";
  Units.Mass gained_mass(start=0, fixed=true) "Net air mass gained since the start";
  Units.Volume V "Gas volume V_int(L) + V_tubing + V_dead";
  Units.VolumeFlowRate V_dot "dV/dt = dV_int/dL dL/dt";
equation
  L_geo = L;
  V = (if rigid then 0 else V_int) + V_tubing + V_dead;
  V_dot = (if rigid then 0 else dV_dL)*L_dot;
  port.p = pressure;
  der(pressure) = n*R_air*T/V*port.m_flow - n*pressure/V*V_dot;
  der(gained_mass) = port.m_flow;
  annotation(Documentation(info="<html><p>dp/dt = n R T/V m_dot - n p/V dV/dt: with
m_dot = 0 the gas keeps p V^n constant (n = 1 isothermal, 1.4 adiabatic). V is the PAM's
internal volume V_int(L) = pi L R^2 - V_B (Seed Eqs. 3.6-3.10) on the force law's range,
continued positive, C2 and falling outside it (PartialBraidRange), plus tubing and dead
volume; dV/dt = dV_int/dL dL/dt. Mirrors pamarm.pneumatics.chamber.</p></html>"));
end Chamber;
