within FmuSwitch;
package Tests "Closed models (F_c a given function of time) used by the checks"
  extends Icons.Package;

  model RigidDrop "RigidContact pushed onto the wall by a smooth force: repeated make and break"
    parameter Real F0(unit="N") = 10 "Mean force";
    parameter Real F1(unit="N") = 5 "Force amplitude";
    parameter Real f(unit="Hz") = 5 "Force frequency";
    constant Real pi = 3.14159265358979323846;
    Plants.RigidContact plant "Plant under test";
  equation
    plant.F_c = F0 + F1*sin(2*pi*f*time);  // (1) F_c a given function of time
    annotation (experiment(StartTime=0, StopTime=0.3, Interval=1e-5, Tolerance=1e-8),
      Documentation(info="<html><p>Closed test model:
<code>F_c(t) = F0 + F1*sin(2*pi*f*t)</code> drops the manipulator from
<code>x0 = -0.01 m</code> onto the wall; it bounces, making and breaking
contact several times.</p></html>"));
  end RigidDrop;

  model CompliantDrop "CompliantContact pushed onto the wall by a smooth force"
    parameter Real F0(unit="N") = 10 "Mean force";
    parameter Real F1(unit="N") = 5 "Force amplitude";
    parameter Real f(unit="Hz") = 5 "Force frequency";
    constant Real pi = 3.14159265358979323846;
    Plants.CompliantContact plant "Plant under test";
  equation
    plant.F_c = F0 + F1*sin(2*pi*f*time);  // (15a) F_c a given function of time
    annotation (experiment(StartTime=0, StopTime=0.3, Interval=1e-5, Tolerance=1e-8),
      Documentation(info="<html><p>Closed test model: as
<a href=\"modelica://FmuSwitch.Tests.RigidDrop\">RigidDrop</a>, with the
compliant wrist; the tip makes and breaks contact.</p></html>"));
  end CompliantDrop;

  annotation (Documentation(info="<html><p>Closed models (no inputs) for
simulation checks, e.g. with rumoca from <code>tests/test_modelica.py</code>.</p></html>"));
end Tests;
