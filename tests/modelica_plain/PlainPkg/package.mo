within;
package PlainPkg "Contact models written the plain way, for the exporter's tests (tests/test_modelica_plain.py)"
  model HuntCrossleyPlain "A Hunt-Crossley wall the usual way: the contact branch is valid only up to its event"
    parameter Real m(unit="kg") = 0.5 "mass";
    parameter Real c = 3e7 "stiffness [N/m^1.5]";
    parameter Real lam(unit="s/m") = 0.3 "damping per unit elastic force";
    input Real push(unit="N") "force pushing the mass into the wall, held by the master";
    output Real pos(unit="m", start=-1e-4, fixed=true) "position, in the wall for pos > 0";
    output Real vel(unit="m/s", start=0, fixed=true) "velocity";
    output Real force(unit="N") "contact force";
  equation
    der(pos) = vel;
    m * der(vel) = push - force;
    force = if pos > 0 then c * pos ^ 1.5 * (1 + lam * vel) else 0;  // pos^1.5: not a number for pos < 0
  end HuntCrossleyPlain;

  model HuntCrossleyMax "The same wall written with max(): the contact branch is defined on both sides"
    parameter Real m(unit="kg") = 0.5 "mass";
    parameter Real c = 3e7 "stiffness [N/m^1.5]";
    parameter Real lam(unit="s/m") = 0.3 "damping per unit elastic force";
    input Real push(unit="N") "force pushing the mass into the wall, held by the master";
    output Real pos(unit="m", start=-1e-4, fixed=true) "position, in the wall for pos > 0";
    output Real vel(unit="m/s", start=0, fixed=true) "velocity";
    output Real force(unit="N") "contact force";
  equation
    der(pos) = vel;
    m * der(vel) = push - force;
    force = if pos > 0 then c * noEvent(max(pos, 0)) ^ 1.5 * (1 + lam * vel) else 0;
  end HuntCrossleyMax;
  model HuntCrossleyCounted "The plain wall with a when-clause counting the deep impacts: the generic event path"
    parameter Real m(unit="kg") = 0.5 "mass";
    parameter Real c = 3e7 "stiffness [N/m^1.5]";
    parameter Real lam(unit="s/m") = 0.3 "damping per unit elastic force";
    input Real push(unit="N") "force pushing the mass into the wall, held by the master";
    output Real pos(unit="m", start=-1e-4, fixed=true) "position, in the wall for pos > 0";
    output Real vel(unit="m/s", start=0, fixed=true) "velocity";
    output Real force(unit="N") "contact force";
    discrete output Real deep(start=0, fixed=true) "impacts deeper than 10 um";
  equation
    der(pos) = vel;
    m * der(vel) = push - force;
    force = if pos > 0 then c * pos ^ 1.5 * (1 + lam * vel) else 0;  // pos^1.5: not a number for pos < 0
    when pos > 1e-5 then
      deep = pre(deep) + 1;
    end when;
  end HuntCrossleyCounted;
  model Drain "A tank emptying through an orifice (Torricelli): sqrt(level) is not a number once it is empty"
    parameter Real k = 1 "outflow coefficient [m^0.5/s]";
    output Real level(unit="m", start=1, fixed=true);
    output Real outflow(unit="m/s") "outflow per unit area";
  equation
    outflow = k * sqrt(level);
    der(level) = -outflow;
  end Drain;
end PlainPkg;
