<!--
  Najafi-Golestanian three-sphere swimmer with prescribed arm lengths
  L_i(t) = l_i + d_i cos(w t + phi_i), for validation against Golestanian-Ajdari.

  Each arm is a fixed tendon arm_i = x_{i+1} - x_i held on its stroke by a stiff servo: the
  builtin general actuator servo_i carries -k_p L - k_v L' as its affine bias, and the actuator
  drive_i (engine plugin mjswim.signal) adds the feed-forward k_p L_ref(t) + k_v L_ref'(t), so
  that the arm follows L_ref with an error of order tension / k_v.  The servo's gains act on
  tendons that join different kinematic trees, which only the discrete integrator folds into its
  implicit step (implicitfast keeps the mass matrix's sparsity and would leave them explicit).
  The hydrodynamic interaction is the engine plugin mjswim.hydro declared in <extension>.

  Dimensionless units (mu = omega = l = 1).  mjswim.engine.multibody overwrites every value.
-->
<mujoco model="mjswim_prescribed">
  <compiler angle="radian" autolimits="true"/>
  <extension>
    <!-- The engine plugins of mjswim (mjswim/engine/plugin.py builds and registers them; see the
         README for opening this file in MuJoCo's viewer).  Values: alpha = 0.05, d = 0.05,
         arm 1 a quarter period ahead (phi1 = pi/2, phi2 = 0). -->
    <plugin plugin="mjswim.hydro">
      <instance name="hydro">
        <config key="bodies" value="sphere1 sphere2 sphere3"/>
        <config key="radius" value="0.05"/>
        <config key="viscosity" value="1"/>
        <config key="mobility" value="oseen"/>
        <config key="damping" value="0.9424777960769379"/>
      </instance>
    </plugin>
    <plugin plugin="mjswim.signal">
      <instance name="drive1">
        <config key="c0" value="94247.7796076938"/>
        <config key="harmonics" value="1 -9424.77796076938 -471.2388980384684"/>
      </instance>
      <instance name="drive2">
        <config key="c0" value="94247.7796076938"/>
        <config key="harmonics" value="1 -471.23889803846896 9424.77796076938"/>
      </instance>
    </plugin>
  </extension>
  <option timestep="0.002" integrator="discrete" gravity="0 0 0" density="0" viscosity="0">
    <flag contact="disable" autoreset="disable"/>
  </option>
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
    <!-- Servo of each arm: the stiff part -k_p L - k_v L' as a builtin affine bias (implicit in
         the discrete integrator), the time-only feed-forward k_p L_ref(t) + k_v L_ref'(t) from
         mjswim.signal on the same tendon.  k_v = 1e4 (6 pi alpha), k_p = 20 k_v. -->
    <general name="servo1" tendon="arm1" gaintype="fixed" gainprm="0" biastype="affine"
             biasprm="0 -188495.5592153876 -9424.77796076938"/>
    <general name="servo2" tendon="arm2" gaintype="fixed" gainprm="0" biastype="affine"
             biasprm="0 -188495.5592153876 -9424.77796076938"/>
    <plugin name="drive1" instance="drive1" tendon="arm1"/>
    <plugin name="drive2" instance="drive2" tendon="arm2"/>
  </actuator>
</mujoco>
