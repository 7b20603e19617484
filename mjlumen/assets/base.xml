<!--
  mjlumen base model: everything that does not repeat (options, defaults, materials, cameras, lights).
  mjlumen.model.build_model() adds what repeats: the robot's links and hinges, the lumen's wall capsules,
  the sheath, the goal marker, and sizes the cameras to the lumen.

  Units: SI (m, kg, s, rad, N). The model is planar: every joint moves in the xy plane, gravity is off
  (the lumen lies in the plane; gravity would act along z, where nothing moves).
-->
<mujoco model="mjlumen">
  <compiler angle="radian" autolimits="true"/>

  <!-- Timestep, joint damping and armature set the quasi-static settling speed: see mjlumen/robot.py.
       Midphase off: every body holds one link or one wall's few capsules, and testing those pairs directly
       is cheaper than walking a bounding-volume tree (5-20% of a substep, python -m train.bench_collision).
       Islands off: the chain is one kinematic tree, so constraint islands never split its solve and their
       discovery is work for nothing; the trajectories are the same bit for bit (python -m train.traj_digest). -->
  <option timestep="0.005" integrator="implicitfast" gravity="0 0 0" cone="pyramidal" jacobian="dense">
    <flag energy="disable" warmstart="enable" midphase="disable" island="disable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="1280" fovy="30"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.55 0.55 0.55" diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="flat" rgb1="0.12 0.12 0.14" rgb2="0.12 0.12 0.14" width="16" height="16"/>
    <material name="tissue" rgba="0.85 0.45 0.45 1" specular="0.1"/>
    <material name="sheath" rgba="0.55 0.55 0.6 1"/>
    <material name="robot" rgba="0.2 0.6 0.95 1" specular="0.3"/>
    <material name="robot_tip" rgba="0.95 0.8 0.2 1" specular="0.3"/>
    <material name="goal" rgba="0.2 0.9 0.3 0.8"/>
    <material name="floor" rgba="0.13 0.13 0.15 1"/>
  </asset>

  <default>
    <default class="robot">
      <!-- Links never collide with each other (a link's contype 2 and conaffinity 1 share no bit), only
           with walls (contype 1, conaffinity 2); priority 1 makes the link's per-geom solref/solimp the
           ones used in link-wall contacts (mjlumen/contact.py). -->
      <geom type="capsule" contype="2" conaffinity="1" condim="1" priority="1" material="robot" density="1000"
            group="2"/>
      <joint type="hinge" axis="0 0 1" limited="true"/>
      <site size="0.0005" rgba="1 1 1 0" group="4"/>
    </default>
    <default class="wall">
      <!-- Walls are static world geoms: they never collide with each other (same body), only with links. -->
      <geom type="capsule" contype="1" conaffinity="2" condim="1" priority="0" material="tissue" group="1"/>
    </default>
    <default class="sheath">
      <geom type="capsule" contype="1" conaffinity="2" condim="1" priority="0" material="sheath" group="3"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="0"/>
      <site group="0"/>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 0 1" dir="0 0 -1" directional="true" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="floor" class="visual" type="plane" size="1 1 0.01" pos="0 0 -0.004" material="floor"/>
    <!-- build_model() sets pos/orthographic extent of both cameras to frame the lumen. -->
    <camera name="top" mode="fixed" pos="0 0 1" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="0.1"/>
    <camera name="oblique" mode="fixed" pos="0 -0.1 0.15" xyaxes="1 0 0 0 0.83 0.56" fovy="45"/>
  </worldbody>
</mujoco>
