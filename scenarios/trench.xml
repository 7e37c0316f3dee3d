<!--
  trench.xml: ground with a trench in front of the 20 t excavator, the scene of the
  dig_and_dump scenario (scene = "trench.xml"). Its worldbody geoms replace the machine
  model's own flat ground; nothing else of this file is used.

  World frame as in mjcf/excavator20t.src.xml: x forward (the machine faces +x at swing = 0),
  y left, z up, ground level z = 0, the swing axis through the origin. The tracks stand on
  `ground_rear` (they reach x = +-1.95 m).

  The trench runs along x, straight ahead of the machine, where the keyframe dig_start puts
  the bucket: its teeth at x = 9.22 m, 0.10 m above ground, the bucket's shell over
  x = 8.29 .. 9.46 m (MuJoCo forward kinematics of the keyframe). The digging stroke (boom
  down, arm in, bucket curl) pulls the teeth from there towards the machine, at most 1.5 m
  deep, and the bucket leaves the trench curled at x of about 4.7 .. 6.2 m.
    length  x = 4.0 .. 10.0 m     (0.5 m beyond the bucket at dig_start, 0.6 m before the
                                   bucket's nearest point on the way out)
    width   y = -0.8 .. 0.8 m     (the 1.1 m bucket with 0.25 m either side)
    depth   1.8 m                 (floor z = -1.8 m)
  Dimensions [E]: a 1.6 m wide, 1.8 m deep utility trench, within the 0.8 m^3 bucket's and
  the 6.7 m digging depth's reach.

  Contacts: every geom here has contype 1 / conaffinity 1, as the model's ground, so it
  touches the tracks (contype 0 / conaffinity 1) and the bucket shell (contype 2 /
  conaffinity 1). Friction 0.5 and MuJoCo's default solref/solimp, the model's ground
  ("ground: friction 0.5 [E]"); a contact takes the larger friction of its pair (tracks
  0.8, bucket 0.6).

  The soil is four boxes from the trench floor up to ground level around the trench; the
  trench floor is a plane at z = -1.8 m (infinite: under the boxes it is hidden and never
  touched). Colours only: the runner copies each geom's rgba, not materials or textures.
-->
<mujoco model="trench">
  <default>
    <geom contype="1" conaffinity="1" condim="3" friction="0.5" rgba="0.42 0.38 0.32 1"/>
  </default>
  <worldbody>
    <!-- trench floor -->
    <geom name="trench_floor" type="plane" pos="0 0 -1.8" size="0 0 0.05"
          rgba="0.33 0.26 0.19 1"/>
    <!-- soil behind the trench, under the machine: x -40 .. 4.0 -->
    <geom name="ground_rear" type="box" pos="-18 0 -0.9" size="22 40 0.9"/>
    <!-- soil beyond the trench's far end: x 10.0 .. 40 -->
    <geom name="ground_front" type="box" pos="25 0 -0.9" size="15 40 0.9"/>
    <!-- soil on the trench's two sides, x 4.0 .. 10.0: y 0.8 .. 40 and -40 .. -0.8 -->
    <geom name="ground_left" type="box" pos="7 20.4 -0.9" size="3 19.6 0.9"/>
    <geom name="ground_right" type="box" pos="7 -20.4 -0.9" size="3 19.6 0.9"/>
  </worldbody>
</mujoco>
