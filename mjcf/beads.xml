<!--
  The frame of a bead swimmer read from a swimmer file (mjswim/swimmers.py): options, visuals,
  defaults, a light and a camera.  mjswim.engine.bead_multibody adds, through MjSpec, one body per
  sphere on three slide joints (x, y, z: free to move in 3D, the isolated Stokes drag as
  implicit joint damping), one spatial tendon per arm between the sphere centres, the arms'
  actuators and springs, and the engine plugins (mjswim.hydro for the hydrodynamic
  interaction, mjswim.signal and mjswim.hill for the arms' drives).  The compiled swimmer is a
  self-contained MJCF (`mjswim view --swimmer NAME --save-xml FILE`).

  Dimensionless units (mu = omega = 1, lengths in the swimmer file's reference length).
-->
<mujoco model="mjswim_beads">
  <!-- masses come from the Stokes number (mjswim.engine.bead_multibody), never from the geoms; saved
       with the model (view --save-xml), since MjSpec bodies carry no inertial clause -->
  <compiler angle="radian" autolimits="true" inertiafromgeom="false" saveinertial="true"/>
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
  </worldbody>
</mujoco>
