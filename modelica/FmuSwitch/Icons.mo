within FmuSwitch;
package Icons "Icons (graphics only, no equations)"
  extends Icons.Package;

  partial package Package "Icon for a package"
    annotation (Icon(graphics={Rectangle(extent={{-100,-100},{100,100}},
          lineColor={0,0,0}, fillColor={240,240,240},
          fillPattern=FillPattern.Solid, radius=20)}));
  end Package;

  annotation (Documentation(info="<html><p>Graphical icons only.</p></html>"));
end Icons;
