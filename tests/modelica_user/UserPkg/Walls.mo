within UserPkg;
package Walls "A user's variant of the rigid plant"
  model StiffPush "A mass pushed onto a Kelvin-Voigt wall whose stiffness is a multiple of k"
    parameter Real m(unit="kg", min=0) = 1 "Mass";
    parameter Real k(unit="N/m", min=0) = 5e5 "Base stiffness";
    parameter Real ratio(min=0) = 2 "Wall stiffness over k";
    parameter Real k_wall(unit="N/m") = ratio*k "Wall stiffness (dependent)";
    parameter Real d(unit="N.s/m", min=0) = 10 "Wall damping";
    parameter Real s0(unit="m") = -0.01 "Initial position";
    input Real force(unit="N", start=0) "Push";
    output Real pos(unit="m") "Position (wall at 0)";
    output Real vel(unit="m/s") "Velocity";
    output Real f_wall(unit="N") "Wall force";
    Real s(start=s0, fixed=true, unit="m");
    Real w(start=0, fixed=true, unit="m/s");
  equation
    der(s) = w;
    m*der(w) = force - f_wall;
    f_wall = if s > 0 then k_wall*s + d*w else 0;
    pos = s;
    vel = w;
  end StiffPush;

  model Spring "A mass on a spring, no relation at all: one mode, exact flow"
    parameter Real m(unit="kg", min=0) = 0.5 "Mass";
    parameter Real c(unit="N/m", min=0) = 200 "Spring";
    input Real force(unit="N", start=0) "Push";
    output Real pos(unit="m") "Position";
    Real s(start=0.01, fixed=true, unit="m");
    Real w(start=0, fixed=true, unit="m/s");
  equation
    der(s) = w;
    m*der(w) = force - c*s;
    pos = s;
  end Spring;
end Walls;
