within FmuSwitch;
package Interfaces "SI types and translational connectors (no Modelica Standard Library)"
  extends Icons.Package;

  type Position = Real (final quantity="Length", final unit="m")
    "Position [m]";
  type Velocity = Real (final quantity="Velocity", final unit="m/s")
    "Velocity [m/s]";
  type Force = Real (final quantity="Force", final unit="N")
    "Force [N]";
  type Mass = Real (final quantity="Mass", final unit="kg", min=0)
    "Mass [kg]";
  type TranslationalSpringConstant = Real (
      final quantity="TranslationalSpringConstant", final unit="N/m")
    "Stiffness [N/m]";
  type TranslationalDampingConstant = Real (
      final quantity="TranslationalDampingConstant", final unit="N.s/m")
    "Viscous damping [N.s/m]";

  connector ForceInput = input Force "Causal force input [N]";
  connector PositionOutput = output Position "Causal position output [m]";
  connector VelocityOutput = output Velocity "Causal velocity output [m/s]";
  connector ForceOutput = output Force "Causal force output [N]";

  connector Flange "1-D translational flange: position s, cut force f"
    Position s "Absolute position of the flange";
    flow Force f "Cut force into the component through the flange";
    annotation (Documentation(info="<html>
<p>Acausal translational connector, as <code>Modelica.Mechanics.Translational.Interfaces.Flange</code>:
connected flanges share <code>s</code>; their cut forces <code>f</code> sum to zero.
A positive <code>f</code> pushes the component in the direction of positive
<code>s</code>.</p></html>"));
  end Flange;

  connector Flange_a "Translational flange (filled square: left/driving side)"
    extends Flange;
    annotation (Icon(graphics={Rectangle(extent={{-100,-100},{100,100}},
          lineColor={0,127,0}, fillColor={0,127,0},
          fillPattern=FillPattern.Solid)}));
  end Flange_a;

  connector Flange_b "Translational flange (hollow square: right/driven side)"
    extends Flange;
    annotation (Icon(graphics={Rectangle(extent={{-100,-100},{100,100}},
          lineColor={0,127,0}, fillColor={255,255,255},
          fillPattern=FillPattern.Solid)}));
  end Flange_b;

  annotation (Documentation(info="<html>
<p>SI types carrying the units of the paper's quantities, causal
input/output connectors for the FMU interface, and the acausal translational
flange used to connect manipulator, wrist and wall.</p></html>"));
end Interfaces;
