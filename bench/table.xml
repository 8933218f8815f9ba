<!-- The default foos table (engine/table.h, docs/config.md) as a MuJoCo model: the peer of
     the foos bench sim MuJoCo comparison. Same geometry, ball, two rods with a slide (lateral) and a
     hinge (angular) joint driven by velocity servos, same sub-step (the benchmark sets
     opt.timestep = 1 / (control_hz * substeps) from the table description). -->
<mujoco model="foos_table">
  <option timestep="0.00208333" gravity="0 -9.81 0" integrator="Euler" cone="pyramidal"/>
  <default>
    <geom friction="0.1 0.005 0.0001" solref="0.004 1" condim="4"/>
    <joint damping="0"/>
  </default>
  <worldbody>
    <!-- field y = 0 (normal +y): a plane's normal is its local z, so rotate -90 deg about x -->
    <geom name="field" type="plane" size="1.2 0.4 0.01" pos="0.6 0 0" euler="-90 0 0"/>
    <!-- side walls z = +-0.34 -->
    <geom name="wall_left" type="box" size="0.62 0.06 0.01" pos="0.6 0.06 0.35"/>
    <geom name="wall_right" type="box" size="0.62 0.06 0.01" pos="0.6 0.06 -0.35"/>
    <!-- goal end wall x = 0 with the mouth |z| < 0.088, y < 0.08 -->
    <geom name="end_left" type="box" size="0.01 0.06 0.126" pos="-0.01 0.06 0.214"/>
    <geom name="end_right" type="box" size="0.01 0.06 0.126" pos="-0.01 0.06 -0.214"/>
    <geom name="crossbar" type="box" size="0.01 0.02 0.088" pos="-0.01 0.10 0"/>
    <!-- far end wall and ceiling -->
    <geom name="far_wall" type="box" size="0.01 0.06 0.35" pos="1.227 0.06 0"/>
    <geom name="ceiling" type="box" size="0.62 0.01 0.35" pos="0.6 0.13 0"/>
    <!-- corner ramps (10 mm high, 50 mm along the diagonal) -->
    <geom name="ramp_left" type="box" size="0.05 0.005 0.05" pos="0.0 0.0 0.34" euler="0 45 11"/>
    <geom name="ramp_right" type="box" size="0.05 0.005 0.05" pos="0.0 0.0 -0.34" euler="0 45 -11"/>
    <body name="ball" pos="0.34 0.0175 0">
      <freejoint/>
      <geom name="ball" type="sphere" size="0.0175" mass="0.024"/>
    </body>
    <body name="goalkeeper" pos="0.0865 0.084 0">
      <joint name="goalkeeper_lateral" type="slide" axis="0 0 1" range="-0.128 0.128" limited="true"/>
      <joint name="goalkeeper_angle" type="hinge" axis="0 0 1" armature="0.0001"/>
      <geom name="goalkeeper_rod" type="cylinder" fromto="0 0 -0.33 0 0 0.33" size="0.008" contype="0" conaffinity="0" mass="0.5"/>
      <geom name="goalkeeper_0" type="capsule" fromto="0 0 0 0 -0.072 0" size="0.011" friction="0.2 0.005 0.0001"/>
    </body>
    <body name="striker" pos="0.3845 0.084 0">
      <joint name="striker_lateral" type="slide" axis="0 0 1" range="-0.117 0.117" limited="true"/>
      <joint name="striker_angle" type="hinge" axis="0 0 1" armature="0.0001"/>
      <geom name="striker_rod" type="cylinder" fromto="0 0 -0.33 0 0 0.33" size="0.008" contype="0" conaffinity="0" mass="0.5"/>
      <geom name="striker_0" type="capsule" fromto="0 0 -0.183 0 -0.072 -0.183" size="0.011" friction="0.2 0.005 0.0001"/>
      <geom name="striker_1" type="capsule" fromto="0 0 0 0 -0.072 0" size="0.011" friction="0.2 0.005 0.0001"/>
      <geom name="striker_2" type="capsule" fromto="0 0 0.183 0 -0.072 0.183" size="0.011" friction="0.2 0.005 0.0001"/>
    </body>
  </worldbody>
  <actuator>
    <!-- velocity servos; ctrl in m/s or rad/s = command x speed limit -->
    <velocity name="goalkeeper_lateral" joint="goalkeeper_lateral" kv="50" ctrlrange="-3.5 3.5" ctrllimited="true"/>
    <velocity name="goalkeeper_angle" joint="goalkeeper_angle" kv="0.02" ctrlrange="-150 150" ctrllimited="true"/>
    <velocity name="striker_lateral" joint="striker_lateral" kv="50" ctrlrange="-3.5 3.5" ctrllimited="true"/>
    <velocity name="striker_angle" joint="striker_angle" kv="0.02" ctrlrange="-150 150" ctrllimited="true"/>
  </actuator>
</mujoco>
