<!--
  Three-sphere swimmer with two Hill-type muscle arms (paper, eqs. ODEsystem1-ODEsystem5).

  Units are the paper's dimensionless ones (mu = omega = l = 1): lengths in body lengths,
  time t* = omega t (period 2 pi), forces in mu omega l^2.  The numbers written here are the
  paper's Table 1 at rest (rest-length split 0.6 CE / 0.4 series spring) so that the file opens as a sensible model in MuJoCo's own viewer;
  mjswim.engine.multibody overwrites every physical value from a Params object through MjSpec.

  Topology (arm i joins sphere i and sphere i+1):
    sphere i   absolute slide joint x_i (qpos = x coordinate, via ref), damping 6 pi alpha
               = the isolated-sphere Stokes drag, integrated implicitly;
    node i     child of sphere i on a relative slide joint ce_i (qpos = length of the
               contractile element): damping B (dashpot), stiffness k_p with springref = rest
               length of the CE (parallel spring), actuator muscle_i with gear -1 (S > 0 contracts), whose
               force sigma_i(t) is the engine plugin mjswim.signal (a Fourier series);
    series_i   fixed tendon x_{i+1} - x_i - ce_i = length of the series spring, stiffness k_s.
  Fixed tendons are linear and signed, so no element can reverse its pull when a length
  passes through zero; the runner still stops if a node leaves the segment between its spheres.
  The spatial tendons draw_* have no stiffness: they only make the arms visible.
  The hydrodynamic interaction between the spheres is the engine plugin mjswim.hydro declared
  in <extension> (a passive force, with per-step checks; see mjswim/engine/plugin.py).
-->
<mujoco model="mjswim_two_muscle">
  <compiler angle="radian" autolimits="true"/>
  <extension>
    <!-- The engine plugins of mjswim (mjswim/engine/plugin.py builds and registers them; see the
         README for opening this file in MuJoCo's viewer).  Values: Table 1 at eps = 0.7. -->
    <plugin plugin="mjswim.hydro">
      <instance name="hydro">
        <config key="bodies" value="sphere1 sphere2 sphere3"/>
        <config key="radius" value="0.1"/>
        <config key="viscosity" value="1"/>
        <config key="mobility" value="oseen"/>
        <config key="damping" value="1.884955592153876"/>
        <config key="nodes" value="ce1 sphere1 sphere2 ce2 sphere2 sphere3"/>
      </instance>
    </plugin>
    <plugin plugin="mjswim.signal">
      <instance name="sigma1">
        <config key="harmonics" value="1 0.7 0"/>
      </instance>
      <instance name="sigma2">
        <config key="harmonics" value="1 0.175 0"/>
      </instance>
    </plugin>
  </extension>
  <option timestep="0.002" integrator="implicitfast" gravity="0 0 0" density="0" viscosity="0">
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
    <material name="node" rgba="0.2 0.2 0.2 1"/>
  </asset>
  <worldbody>
    <light name="top" pos="0 -1 2" dir="0 0.4 -1"/>
    <camera name="side" pos="0 -1.6 0" xyaxes="1 0 0 0 0 1"/>
    <camera name="follow" mode="trackcom" pos="0 -1.6 0" xyaxes="1 0 0 0 0 1"/>
    <body name="sphere1" pos="-0.5 0 0">
      <joint name="x1" ref="-0.5" damping="1.884955592153876"/>
      <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="sphere1" type="sphere" size="0.1" material="sphere"/>
      <site name="sphere1"/>
      <body name="node1" pos="0.3 0 0">
        <joint name="ce1" ref="0.3" damping="0.5" stiffness="1.5" springref="0.3"/>
        <inertial pos="0 0 0" mass="0.0005" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="node1" type="sphere" size="0.02" material="node"/>
        <site name="node1"/>
      </body>
    </body>
    <body name="sphere2" pos="0 0 0">
      <joint name="x2" ref="0" damping="1.884955592153876"/>
      <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="sphere2" type="sphere" size="0.1" material="sphere"/>
      <site name="sphere2"/>
      <body name="node2" pos="0.3 0 0">
        <joint name="ce2" ref="0.3" damping="0.5" stiffness="1.5" springref="0.3"/>
        <inertial pos="0 0 0" mass="0.0005" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="node2" type="sphere" size="0.02" material="node"/>
        <site name="node2"/>
      </body>
    </body>
    <body name="sphere3" pos="0.5 0 0">
      <joint name="x3" ref="0.5" damping="1.884955592153876"/>
      <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="sphere3" type="sphere" size="0.1" material="sphere"/>
      <site name="sphere3"/>
    </body>
  </worldbody>
  <tendon>
    <fixed name="series1" stiffness="2" springlength="0.2">
      <joint joint="x2" coef="1"/>
      <joint joint="x1" coef="-1"/>
      <joint joint="ce1" coef="-1"/>
    </fixed>
    <fixed name="series2" stiffness="2" springlength="0.2">
      <joint joint="x3" coef="1"/>
      <joint joint="x2" coef="-1"/>
      <joint joint="ce2" coef="-1"/>
    </fixed>
    <fixed name="arm1">
      <joint joint="x2" coef="1"/>
      <joint joint="x1" coef="-1"/>
    </fixed>
    <fixed name="arm2">
      <joint joint="x3" coef="1"/>
      <joint joint="x2" coef="-1"/>
    </fixed>
    <spatial name="draw_ce1" width="0.012" rgba="0.8 0.1 0.1 1">
      <site site="sphere1"/>
      <site site="node1"/>
    </spatial>
    <spatial name="draw_series1" width="0.006" rgba="0.1 0.3 0.8 1">
      <site site="node1"/>
      <site site="sphere2"/>
    </spatial>
    <spatial name="draw_ce2" width="0.012" rgba="0.8 0.1 0.1 1">
      <site site="sphere2"/>
      <site site="node2"/>
    </spatial>
    <spatial name="draw_series2" width="0.006" rgba="0.1 0.3 0.8 1">
      <site site="node2"/>
      <site site="sphere3"/>
    </spatial>
  </tendon>
  <actuator>
    <!-- Active tension sigma_i(t*) of each muscle, a Fourier series in time (mjswim.signal). -->
    <plugin name="muscle1" instance="sigma1" joint="ce1" gear="-1"/>
    <plugin name="muscle2" instance="sigma2" joint="ce2" gear="-1"/>
  </actuator>
</mujoco>
