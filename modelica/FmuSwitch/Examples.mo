within FmuSwitch;
package Examples "Closed loops of the paper: plant + sampled SwitchedController, ready to simulate"
  extends Icons.Package;

  model PaperFig2 "Fig. 2 of the paper: rigid manipulator, b_f = 5 N.s/m (Theorem 1 fails: the manipulator bounces)"
    Plants.RigidContact plant(x0=-0.005, v0=0.0, M=1.0, b=0.0, k_e=1000000.0, b_e=10.0) "Plant, scenario paper-fig2";
    Controllers.SwitchedController controller(
      M_a=0.8, k_p=4000.0, k_d=80.0, k_f=1.0, b_f=5.0,
      ke_hat=1000000.0, be_hat=10.0, h=1e-05, t0=0.0,
      n=7, tStop=0.34,
      tk={0.0, 0.04, 0.1, 0.10038, 0.17, 0.21, 0.25},
      kind={0, 0, 1, 1, 1, 1, 0},
      c={0.0, 0.0, 5.263157894736587e-09, -5.26352936941894e-09, -3.7126130772777545e-13, 2.438718750392651e-12, 0.0},
      a=[-0.005, 0.0, 0.0, 543.75, -20078.125000000004, 199218.74999999997;
         -0.0012, 0.02, 0.0, -1.0038909004495409e-14, 2.509727251123852e-13, -1.6731515007492346e-12;
         0.2, 20000.0, -26315789.473683022, -0.0031077827777816654, 0.0, 0.0;
         4.0, 0.0, 1856.839950546987, -17780.713880561016, 0.0, 0.0;
         7.0, 0.0, 0.0, 0.0, 0.0, 0.0;
         7.0, 0.0, -12187.499999999995, 203124.99999999988, 0.0, 0.0;
         5.000024362812499e-07, -2.436281250006956e-07, 0.012181406249999978, -68.99983077784674, 1147.7416978535152, -5097.733005749275])
      "Controller (3a)/(3b) at 100000 Hz with the reference of scenario paper-fig2";
  equation
    controller.x = plant.x;      // (3) measured position
    controller.v = plant.v;      // (3) measured velocity
    controller.F_e = plant.F_e;  // (3) measured contact force
    plant.F_c = controller.F_c;  // (1) control force, held between samples
    annotation (experiment(StartTime=0.0, StopTime=0.4, Interval=1e-05, Tolerance=1e-8),
      Documentation(info="<html>
<p>Fig. 2 of the paper: rigid manipulator, b_f = 5 N.s/m (Theorem 1 fails: the manipulator bounces). Generated from the scenario <code>paper-fig2</code> of fmu_switch
(<code>fmu-switch export-modelica paper-fig2</code>); simulate it as it is. The
controller samples <code>x, v, F_e</code> every <code>h</code> and holds
<code>F_c</code>, as <code>fmu_switch.simulate</code> does.</p></html>"));
  end PaperFig2;

  model PaperFig3 "Fig. 3 of the paper: rigid manipulator, b_f = 9000 N.s/m (no bouncing, sluggish force response)"
    Plants.RigidContact plant(x0=-0.005, v0=0.0, M=1.0, b=0.0, k_e=1000000.0, b_e=10.0) "Plant, scenario paper-fig3";
    Controllers.SwitchedController controller(
      M_a=0.8, k_p=4000.0, k_d=80.0, k_f=1.0, b_f=9000.0,
      ke_hat=1000000.0, be_hat=10.0, h=1e-05, t0=0.0,
      n=7, tStop=0.34,
      tk={0.0, 0.04, 0.1, 0.10038, 0.17, 0.21, 0.25},
      kind={0, 0, 1, 1, 1, 1, 0},
      c={0.0, 0.0, 5.263157894736587e-09, -5.26352936941894e-09, -3.7126130772777545e-13, 2.438718750392651e-12, 0.0},
      a=[-0.005, 0.0, 0.0, 543.75, -20078.125000000004, 199218.74999999997;
         -0.0012, 0.02, 0.0, -1.0038909004495409e-14, 2.509727251123852e-13, -1.6731515007492346e-12;
         0.2, 20000.0, -26315789.473683022, -0.0031077827777816654, 0.0, 0.0;
         4.0, 0.0, 1856.839950546987, -17780.713880561016, 0.0, 0.0;
         7.0, 0.0, 0.0, 0.0, 0.0, 0.0;
         7.0, 0.0, -12187.499999999995, 203124.99999999988, 0.0, 0.0;
         5.000024362812499e-07, -2.436281250006956e-07, 0.012181406249999978, -68.99983077784674, 1147.7416978535152, -5097.733005749275])
      "Controller (3a)/(3b) at 100000 Hz with the reference of scenario paper-fig3";
  equation
    controller.x = plant.x;      // (3) measured position
    controller.v = plant.v;      // (3) measured velocity
    controller.F_e = plant.F_e;  // (3) measured contact force
    plant.F_c = controller.F_c;  // (1) control force, held between samples
    annotation (experiment(StartTime=0.0, StopTime=0.4, Interval=1e-05, Tolerance=1e-8),
      Documentation(info="<html>
<p>Fig. 3 of the paper: rigid manipulator, b_f = 9000 N.s/m (no bouncing, sluggish force response). Generated from the scenario <code>paper-fig3</code> of fmu_switch
(<code>fmu-switch export-modelica paper-fig3</code>); simulate it as it is. The
controller samples <code>x, v, F_e</code> every <code>h</code> and holds
<code>F_c</code>, as <code>fmu_switch.simulate</code> does.</p></html>"));
  end PaperFig3;

  model PaperFig5 "Fig. 5 of the paper: compliant wrist (M_t = 0.05 kg, k_t = 5e4 N/m, b_t = 171 N.s/m), b_f = 5 N.s/m"
    Plants.CompliantContact plant(x0=-0.005, v0=0.0, M=1.0, b=0.0, k_e=1000000.0, b_e=10.0, M_t=0.05, k_t=50000.0, b_t=171.0, x_t0=-0.005, v_t0=0.0) "Plant, scenario paper-fig5";
    Controllers.SwitchedController controller(
      M_a=0.8, k_p=4000.0, k_d=80.0, k_f=1.0, b_f=5.0,
      ke_hat=47619.04761904762, be_hat=162.85714285714286, h=1e-05, t0=0.0,
      n=7, tStop=0.34,
      tk={0.0, 0.04, 0.1, 0.10156, 0.17, 0.21, 0.25},
      kind={0, 0, 1, 1, 1, 1, 0},
      c={0.0, 0.0, 0.00014995384615383434, -5.596259205272613e-05, -8.495614153787633e-07, 7.010880877238396e-06, 0.0},
      a=[-0.005, 0.0, 0.0, 543.75, -20078.125000000004, 199218.74999999997;
         -0.0012, 0.02, 0.0, -1.0038909004495409e-14, 2.509727251123852e-13, -1.6731515007492346e-12;
         3.257142857142857, 952.3809523809524, -305250.30525030213, -2.0470783950905846e-06, 0.0, 0.0;
         4.0, 0.0, 1921.4208881849174, -18716.353868935486, 0.0, 0.0;
         7.0, 0.0, 0.0, 0.0, 0.0, 0.0;
         7.0, 0.0, -12187.499999999995, 203124.99999999988, 0.0, 0.0;
         1.5463359933244628e-05, -0.0014512748342820512, 0.21217468337456682, -74.79669409440613, 1209.310735014746, -5320.928532181285])
      "Controller (3a)/(3b) at 100000 Hz with the reference of scenario paper-fig5";
  equation
    controller.x = plant.x;      // (3) measured position
    controller.v = plant.v;      // (3) measured velocity
    controller.F_e = plant.F_e;  // (3) measured contact force
    plant.F_c = controller.F_c;  // (1) control force, held between samples
    annotation (experiment(StartTime=0.0, StopTime=0.4, Interval=1e-05, Tolerance=1e-8),
      Documentation(info="<html>
<p>Fig. 5 of the paper: compliant wrist (M_t = 0.05 kg, k_t = 5e4 N/m, b_t = 171 N.s/m), b_f = 5 N.s/m. Generated from the scenario <code>paper-fig5</code> of fmu_switch
(<code>fmu-switch export-modelica paper-fig5</code>); simulate it as it is. The
controller samples <code>x, v, F_e</code> every <code>h</code> and holds
<code>F_c</code>, as <code>fmu_switch.simulate</code> does.</p></html>"));
  end PaperFig5;

  annotation (Documentation(info="<html>
<p>The paper's closed loops (Figs. 2, 3 and 5): a plant of
<a href=\"modelica://FmuSwitch.Plants\">Plants</a> and the sampled
<a href=\"modelica://FmuSwitch.Controllers.SwitchedController\">SwitchedController</a>
with the scenario's gains and reference. Regenerate the tables with
<code>fmu-switch export-modelica SCENARIO</code>.</p></html>"));
end Examples;
