<!-- The body and head of MuJoCo Menagerie's Robotis OP3 (robotis_op3/op3.xml), Apache-2.0: see
     ATTRIBUTION.md. Changed: the meshes, the arms and the legs removed; everything else as published. -->
<mujoco model="robotis_op3">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <joint damping="1.084" armature="0.045" frictionloss="0.03"/>
    <site group="5" type="sphere"/>
    <position kp="21.1" ctrlrange="-3.141592 3.141592" forcerange="-5 5"/>
  </default>

  <worldbody>
    <light name="spotlight" mode="targetbodycom" target="body_link" pos="0 -1 2"/>
    <body name="body_link" pos="0 0 0.3">
      <inertial pos="-0.01501 0.00013 0.06582" quat="0.704708 0.704003 0.0667707 -0.0575246" mass="1.34928"
        diaginertia="0.00341264 0.00316574 0.00296931"/>
      <freejoint/>
      <site name="torso"/>
      <body name="head_pan_link" pos="-0.001 0 0.1365">
        <inertial pos="0.00233 0 0.00823" quat="0.663575 0.663575 0.244272 -0.244272" mass="0.01176"
          diaginertia="4.23401e-06 3.60599e-06 1.65e-06"/>
        <joint name="head_pan" axis="0 0 1"/>
        <body name="head_tilt_link" pos="0.01 0.019 0.0285">
          <inertial pos="0.0023 -0.01863 0.0277" quat="0.997312 0.00973825 0.0726131 -0.00102702" mass="0.13631"
            diaginertia="0.000107452 8.72266e-05 4.39413e-05"/>
          <joint name="head_tilt" axis="0 -1 0"/>
          <camera name="egocentric" pos="0.01425 -0.019 0.04975" fovy="43.3" mode="fixed"
            euler="0.0 -1.570796 -1.570796"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="head_pan_act" joint="head_pan"/>
    <position name="head_tilt_act" joint="head_tilt"/>
  </actuator>
</mujoco>
