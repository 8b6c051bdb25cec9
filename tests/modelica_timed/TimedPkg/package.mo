package TimedPkg "Models written the way Modelica users write them: time events, sampled when-clauses, a relay (tests/test_modelica_timed.py)"
  model Kick "A mass falling under gravity, its velocity reversed and doubled at t_kick (a time event)"
    parameter Real t_kick(unit = "s") = 0.0125 "time of the kick";
    parameter Real g(unit = "m/s2") = 9.81;
    Real pos(unit = "m", start = 1.0, fixed = true);
    Real vel(unit = "m/s", start = 0.0, fixed = true);
  equation
    der(pos) = vel;
    der(vel) = -g;
    when time >= t_kick then
      reinit(vel, -2 * pre(vel));
    end when;
  end Kick;

  model KickedBall "A bouncing ball (a state event) kicked upward at t_kick (a time event)"
    parameter Real e = 0.8 "coefficient of restitution";
    parameter Real g(unit = "m/s2") = 9.81;
    parameter Real t_kick(unit = "s") = 0.6;
    parameter Real dv(unit = "m/s") = 3.0 "velocity added by the kick";
    Real h(unit = "m", start = 1.0, fixed = true);
    Real v(unit = "m/s", start = 0.0, fixed = true);
  equation
    der(h) = v;
    der(v) = -g;
    when h < 0 then
      reinit(v, -e * pre(v));
    end when;
    when time >= t_kick then
      reinit(v, pre(v) + dv);
    end when;
  end KickedBall;

  model SampledPI "A first-order plant under a PI controller sampled every Ts, its output held between samples"
    parameter Real a(unit = "1/s") = 20 "plant pole";
    parameter Real Ts(unit = "s") = 0.01 "sampling interval";
    parameter Real kp = 2;
    parameter Real ki = 40;
    parameter Real r = 1 "set point";
    Real x(start = 0, fixed = true);
    discrete Real e(start = 0, fixed = true) "error at the last sample";
    discrete Real I(start = 0, fixed = true) "integral at the last sample";
    discrete Real u(start = 0, fixed = true) "control, held";
    Integer n(start = 0, fixed = true) "samples taken";
  equation
    der(x) = -a * x + u;
    when {sample(0, Ts), initial()} then
      e = r - x;
      I = pre(I) + Ts * e;
      u = kp * e + ki * I;
      n = pre(n) + 1;
    end when;
  end SampledPI;

  model Relay "An integrator driven by a relay with hysteresis: up to x = 1, down to x = -1"
    Real x(start = 0, fixed = true);
    Boolean up(start = true, fixed = true);
    Integer switches(start = 0, fixed = true);
    Integer rises(start = 0, fixed = true) "times up became true";
  equation
    der(x) = if up then 1.0 else -1.0;
    when x > 1 or x < -1 then
      up = not pre(up);
    end when;
    when change(up) then
      switches = pre(switches) + 1;
    end when;
    when edge(up) then
      rises = pre(rises) + 1;
    end when;
  end Relay;

  model StepResponse "A first-order lag driven by a step written as an if-expression of time"
    parameter Real t_step(unit = "s") = 0.0125;
    parameter Real height = 2.0;
    parameter Real tau(unit = "s") = 0.01;
    Real y "the step";
    Real x(start = 0, fixed = true);
  equation
    y = if time >= t_step then height else 0;
    tau * der(x) = y - x;
  end StepResponse;

  model CoulombSlide "A block sliding to rest under Coulomb friction, then stuck"
    parameter Real mu = 0.3 "friction coefficient";
    parameter Real g(unit = "m/s2") = 9.81;
    parameter Real v0(unit = "m/s") = 2.0;
    Real x(unit = "m", start = 0, fixed = true);
    Real v(unit = "m/s", start = v0, fixed = true);
    Boolean stuck(start = false, fixed = true);
  equation
    der(x) = v;
    der(v) = if stuck then 0 else -mu * g;
    when v < 0 then
      stuck = true;
      reinit(v, 0);
    end when;
  end CoulombSlide;
end TimedPkg;
