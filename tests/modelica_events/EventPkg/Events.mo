within EventPkg;
package Events "Event handling of the exporter: reinit, discrete variables, two relations"
  model BouncingBall "A ball dropped on the ground, its velocity reversed and scaled by e at each bounce"
    parameter Real g(unit="m/s2", min=0) = 9.81 "Gravity";
    parameter Real e(min=0, max=1) = 0.8 "Coefficient of restitution";
    parameter Real h0(unit="m") = 1 "Initial height";
    output Real h(unit="m", start=h0, fixed=true) "Height";
    output Real v(unit="m/s", start=0, fixed=true) "Velocity";
  equation
    der(h) = v;
    der(v) = -g;
    when h < 0 then
      reinit(v, -e*pre(v));
    end when;
  end BouncingBall;

  model Marker "The bouncing ball with when/elsewhen: k = 1 at each bounce, 2 when it rises through h_m"
    parameter Real g(unit="m/s2", min=0) = 9.81 "Gravity";
    parameter Real e(min=0, max=1) = 0.8 "Coefficient of restitution";
    parameter Real h_m(unit="m") = 0.5 "Mark";
    output Real h(unit="m", start=1, fixed=true) "Height";
    output Real v(unit="m/s", start=0, fixed=true) "Velocity";
    discrete output Real k(start=0) "1 after a bounce, 2 after rising through h_m";
  equation
    der(h) = v;
    der(v) = -g;
    when h < 0 then
      reinit(v, -e*pre(v));
      k = 1;
    elsewhen h > h_m then
      k = 2;
    end when;
  end Marker;

  model Gate "A relation of the input only: x ramps up while u > u_0, down otherwise"
    parameter Real u_0 = 0.5 "Threshold";
    input Real u(start=0) "Command";
    output Real x(start=0, fixed=true) "Ramp";
  equation
    der(x) = if u > u_0 then 1 else -1;
  end Gate;

  model DragBall "The bouncing ball with a cubic air drag: nonlinear, the adaptive integrator"
    parameter Real g(unit="m/s2", min=0) = 9.81 "Gravity";
    parameter Real e(min=0, max=1) = 0.8 "Coefficient of restitution";
    parameter Real c_d(unit="s/m2", min=0) = 0.05 "Drag coefficient (per unit mass)";
    parameter Real h0(unit="m") = 1 "Initial height";
    output Real h(unit="m", start=h0, fixed=true) "Height";
    output Real v(unit="m/s", start=0, fixed=true) "Velocity";
  equation
    der(h) = v;
    der(v) = -g - c_d*v^3;
    when h < 0 then
      reinit(v, -e*pre(v));
    end when;
  end DragBall;

  model Counter "An oscillator; n counts the downward crossings of x = x_c, y integrates n"
    parameter Real w0(unit="rad/s", min=0) = 6.283185307179586 "Angular frequency";
    parameter Real A(unit="m") = 2 "Amplitude";
    parameter Real x_c(unit="m") = 1 "Threshold";
    output Real x(unit="m", start=A, fixed=true) "Position";
    Real u(unit="m/s", start=0, fixed=true) "Velocity";
    output Real y(start=0, fixed=true) "Integral of n";
    discrete Integer n(start=0) "Number of crossings";
    discrete Real t_last(unit="s", start=-1) "Time of the last crossing";
    discrete Integer m(start=0) "Times n passed 2: set in the event iteration of n's event";
  equation
    der(x) = u;
    der(u) = -w0^2*x;
    der(y) = n;
    when x < x_c then
      n = pre(n) + 1;
      t_last = time;
    end when;
    when n > 2 then
      m = pre(m) + 1;
    end when;
  end Counter;

  model TwoWalls "A mass between two Kelvin-Voigt walls at -d and +d, pushed by F"
    parameter Real M(unit="kg", min=0) = 1 "Mass";
    parameter Real k(unit="N/m", min=0) = 1e4 "Wall stiffness";
    parameter Real c(unit="N.s/m", min=0) = 5 "Wall damping";
    parameter Real d(unit="m", min=0) = 0.01 "Half gap between the walls";
    parameter Real s0(unit="m") = 0 "Initial position";
    parameter Real w0(unit="m/s") = 0.5 "Initial velocity";
    input Real F(unit="N", start=0) "Push";
    output Real x(unit="m") "Position";
    output Real v(unit="m/s") "Velocity";
    output Real F_w(unit="N") "Wall force";
    Real s(start=s0, fixed=true, unit="m");
    Real w(start=w0, fixed=true, unit="m/s");
  equation
    der(s) = w;
    M*der(w) = F - F_w;
    F_w = if s > d then k*(s - d) + c*w else if s < -d then k*(s + d) + c*w else 0;
    x = s;
    v = w;
  end TwoWalls;

  model ContactFriction "A mass pushed onto a Kelvin-Voigt wall, Coulomb friction with a linear zone |v| < v_s: three relations"
    parameter Real M(unit="kg", min=0) = 1 "Mass";
    parameter Real k_e(unit="N/m", min=0) = 1e4 "Wall stiffness";
    parameter Real b_e(unit="N.s/m", min=0) = 2 "Wall damping";
    parameter Real F_C(unit="N", min=0) = 2 "Coulomb friction force";
    parameter Real v_s(unit="m/s", min=0) = 0.01 "Half width of the linear (stick) zone";
    parameter Real x0(unit="m") = -0.01 "Initial position";
    input Real F_c(unit="N", start=0) "Push";
    output Real x(unit="m") "Position (wall at 0)";
    output Real v(unit="m/s") "Velocity";
    output Real F_e(unit="N") "Wall force";
    output Real F_f(unit="N") "Friction force";
    Real s(start=x0, fixed=true, unit="m");
    Real w(start=0, fixed=true, unit="m/s");
  equation
    der(s) = w;
    M*der(w) = F_c - F_e - F_f;
    F_e = if s > 0 then k_e*s + b_e*w else 0;
    F_f = if w > v_s then F_C else if w < -v_s then -F_C else F_C*w/v_s;
    x = s;
    v = w;
  end ContactFriction;
end Events;
