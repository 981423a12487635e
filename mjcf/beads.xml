<!--
  The frame of every swimmer mjswim runs (a swimmer file, mjswim/swimmers.py; the paper's
  swimmers are files too): options, visuals, defaults, materials, a light and the cameras.
  mjswim/engine/builder.py adds, through MjSpec, one body per sphere on slide joints (one along
  the line of a swimmer on a coordinate line in free space, else x, y, z; the isolated Stokes
  drag as implicit joint damping), one tendon per arm, the arms' servos, springs and muscles,
  and the engine plugins (mjswim.hydro for the hydrodynamic interaction, mjswim.signal and
  mjswim.hill for the arms' drives).  The compiled swimmer is a self-contained MJCF
  (`mjswim view --swimmer NAME --save-xml FILE`; the shipped two_muscle.xml, muscle_spring.xml
  and prescribed.xml are such files).

  Dimensionless units (mu = omega = 1, lengths in the swimmer file's reference length).
  No contacts and no constraint stage: a swimmer has no joint limits, equalities or contacts
  (the fluid is the plugin's force), and the stage would cost 6 % of every step for nothing.
-->
<mujoco model="mjswim">
  <!-- masses come from the Stokes number (mjswim/engine/builder.py), never from the geoms -->
  <compiler angle="radian" autolimits="true" inertiafromgeom="false" saveinertial="true"/>
  <option timestep="0.002" integrator="discrete" gravity="0 0 0" density="0" viscosity="0">
    <flag contact="disable" constraint="disable" autoreset="disable"/>
  </option>
  <statistic center="0 0 0" extent="1.2"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0"/>
    <site size="0.005" rgba="0 0 0 0"/>
    <joint type="slide"/>
    <tendon width="0.008" rgba="0.1 0.3 0.8 1"/>
  </default>
  <asset>
    <material name="sphere" rgba="0.85 0.55 0.25 0.6"/>
    <material name="node" rgba="0.2 0.2 0.2 1"/>
  </asset>
  <worldbody>
    <light name="top" pos="0 -1 2" dir="0 0.4 -1"/>
    <camera name="side" pos="0 -1.6 0" xyaxes="1 0 0 0 0 1"/>
    <camera name="follow" mode="trackcom" pos="0 -1.6 0" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
