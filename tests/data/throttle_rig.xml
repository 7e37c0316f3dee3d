<!-- A cylinder lifting 200 kg on a vertical slide, fed through the test-only element type
     `throttle` (tests/c/family_throttle.c) from a pump with a main relief; the rod side
     returns to tank through a line orifice. The throttle's drive= names the cylinder's
     actuator, so its ctrl is the throttle's command. Friction is off (Fpre=0 fc=0 b=0) so
     that the speed follows from the orifice and relief laws alone. Loads only with a
     library built with the throttle family (tests/test_new_type.py builds one). -->
<mujoco model="throttle_rig">
  <option timestep="0.001" integrator="implicitfast"/>
  <extension>
    <plugin plugin="excahyd.hydraulics">
      <instance name="hyd">
        <config key="netlist" value="excahyd 1; fluid alpha=0 beta=1.5e9; tank T;
          node P V=1e-3; node A V=5e-4; node B V=5e-4;
          pump H1 in=T out=P D=20e-6 speed=157.08 etav=0.95 prated=16e6;
          relief KP1 in=P out=T pcrack=15e6 pfull=16.5e6 amax=2e-5;
          throttle TH1 in=P out=A amax=2e-6 stroke=0.005 tau=0.02 drive=lift;
          orifice RB in=B out=T area=1e-4;
          cylinder lift A=A B=B bore=0.1 rod=0.05 stroke=0.8 Lmin=1.0 VdA=0 VdB=0 Fpre=0 fc=0 b=0"/>
      </instance>
    </plugin>
  </extension>
  <worldbody>
    <site name="base" pos="0 0 0"/>
    <body name="mass" pos="0 0 1.2">
      <joint name="z" type="slide" axis="0 0 1" range="-0.25 0.65"/>
      <inertial pos="0 0 0" mass="200" diaginertia="1 1 1"/>
      <site name="top" pos="0 0 0"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="lift_pins" limited="true" range="1.0 1.8" solreflimit="0.002 1">
      <site site="base"/>
      <site site="top"/>
    </spatial>
  </tendon>
  <actuator>
    <plugin name="lift" instance="hyd" tendon="lift_pins"/>
  </actuator>
  <sensor>
    <plugin name="hydsig" instance="hyd"/>
  </sensor>
</mujoco>
