<!--
  Najafi-Golestanian three-sphere swimmer with prescribed arm lengths
  L_i(t) = l_i + d_i cos(w t + phi_i), for validation against Golestanian-Ajdari.

  Each arm is a fixed tendon arm_i = x_{i+1} - x_i driven by a stiff servo (general actuator,
  gain 1, affine bias -k_p L - k_v L') whose control is k_p L_ref(t) + k_v L_ref'(t), so that the
  arm follows L_ref with an error of order tension / k_v.  The velocity gain is an actuator
  velocity derivative, which the implicitfast integrator treats implicitly.

  Dimensionless units (mu = omega = l = 1).  mjswim.multibody overwrites every value.
-->
<mujoco model="mjswim_prescribed">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" gravity="0 0 0" density="0" viscosity="0">
    <flag contact="disable" autoreset="disable"/>
  </option>
  <size nuserdata="4"/>
  <statistic center="0 0 0" extent="1.2"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0"/>
    <site size="0.005" rgba="0 0 0 0"/>
    <joint type="slide" axis="1 0 0"/>
  </default>
  <asset>
    <material name="sphere" rgba="0.85 0.55 0.25 0.6"/>
  </asset>
  <worldbody>
    <light name="top" pos="0 -1 2" dir="0 0.4 -1"/>
    <camera name="side" pos="0 -1.6 0" xyaxes="1 0 0 0 0 1"/>
    <camera name="follow" mode="trackcom" pos="0 -1.6 0" xyaxes="1 0 0 0 0 1"/>
    <body name="sphere1" pos="-0.5 0 0">
      <joint name="x1" ref="-0.5" damping="0.9424777960769379"/>
      <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="sphere1" type="sphere" size="0.05" material="sphere"/>
      <site name="sphere1"/>
    </body>
    <body name="sphere2" pos="0 0 0">
      <joint name="x2" ref="0" damping="0.9424777960769379"/>
      <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="sphere2" type="sphere" size="0.05" material="sphere"/>
      <site name="sphere2"/>
    </body>
    <body name="sphere3" pos="0.5 0 0">
      <joint name="x3" ref="0.5" damping="0.9424777960769379"/>
      <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="sphere3" type="sphere" size="0.05" material="sphere"/>
      <site name="sphere3"/>
    </body>
  </worldbody>
  <tendon>
    <fixed name="arm1">
      <joint joint="x2" coef="1"/>
      <joint joint="x1" coef="-1"/>
    </fixed>
    <fixed name="arm2">
      <joint joint="x3" coef="1"/>
      <joint joint="x2" coef="-1"/>
    </fixed>
    <spatial name="draw_arm1" width="0.008" rgba="0.1 0.3 0.8 1">
      <site site="sphere1"/>
      <site site="sphere2"/>
    </spatial>
    <spatial name="draw_arm2" width="0.008" rgba="0.1 0.3 0.8 1">
      <site site="sphere2"/>
      <site site="sphere3"/>
    </spatial>
  </tendon>
  <actuator>
    <general name="servo1" tendon="arm1" gaintype="fixed" gainprm="1" biastype="affine"
             biasprm="0 -1000 -100"/>
    <general name="servo2" tendon="arm2" gaintype="fixed" gainprm="1" biastype="affine"
             biasprm="0 -1000 -100"/>
  </actuator>
  <custom>
    <!-- Filled in by mjswim.multibody: layout documented in mjswim/native/hydro_callbacks.c. -->
    <numeric name="mjswim_hydro" size="20"/>
    <numeric name="mjswim_ctrl" size="64"/>
  </custom>
</mujoco>
