<mujoco model="mjlumen">
  <compiler angle="radian"/>

  <option timestep="0.005" gravity="0 0 0" integrator="implicitfast" jacobian="dense">
    <flag midphase="disable" island="disable"/>
  </option>

  <visual>
    <global fovy="30" offwidth="1280" offheight="1280"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.55 0.55 0.55" diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
  </visual>

  <default>
    <default class="robot">
      <joint limited="true"/>
      <geom type="capsule" contype="2" condim="1" group="2" priority="1" material="robot"/>
      <site size="0.0005 0.005 0.005" group="4" rgba="1 1 1 0"/>
    </default>
    <default class="wall">
      <geom type="capsule" conaffinity="2" condim="1" group="1" material="tissue"/>
    </default>
    <default class="sheath">
      <geom type="capsule" conaffinity="2" condim="1" group="3" material="sheath"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0"/>
    </default>
  </default>

  <asset>
    <texture type="skybox" colorspace="auto" name="skybox" builtin="flat" rgb1="0.12 0.12 0.14" rgb2="0.12 0.12 0.14" width="16" height="96"/>
    <material name="tissue" specular="0.1" rgba="0.85 0.45 0.45 1"/>
    <material name="sheath" rgba="0.55 0.55 0.6 1"/>
    <material name="robot" specular="0.3" rgba="0.2 0.6 0.95 1"/>
    <material name="robot_tip" specular="0.3" rgba="0.95 0.8 0.2 1"/>
    <material name="goal" rgba="0.2 0.9 0.3 0.8"/>
    <material name="floor" rgba="0.13 0.13 0.15 1"/>
  </asset>

  <worldbody>
    <geom name="floor" class="visual" size="1 1 0.01" pos="0 0 -0.004" type="plane" material="floor"/>
    <site name="goal" class="visual" size="0.00183757" pos="0.0570456 0.0154188 0" material="goal"/>
    <camera name="top" projection="orthographic" pos="0.0340895 0.0133409 1" fovy="0.10996"/>
    <camera name="oblique" quat="0.956286 0.292434 0 0" pos="0.0340895 -0.0724282 0.114359"/>
    <light name="top" castshadow="false" pos="0 0 1" diffuse="0.3 0.3 0.3" type="directional"/>
    <body name="carriage" pos="-0.09 0 0">
      <joint name="insertion" type="slide" range="0 0.09" armature="0.001" damping="0.5" axis="1 0 0" limited="true"/>
      <geom name="carriage_marker" class="visual" size="0.001" mass="1e-05" material="sheath"/>
      <body name="link_0">
        <joint name="hinge_0" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
        <geom name="link_0_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.971541 0.971541"/>
        <body name="link_1" pos="0.005 0 0">
          <joint name="hinge_1" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
          <geom name="link_1_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.971903 0.971903"/>
          <body name="link_2" pos="0.005 0 0">
            <joint name="hinge_2" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
            <geom name="link_2_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.972779 0.972779"/>
            <body name="link_3" pos="0.005 0 0">
              <joint name="hinge_3" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
              <geom name="link_3_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.97422 0.97422"/>
              <body name="link_4" pos="0.005 0 0">
                <joint name="hinge_4" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                <geom name="link_4_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.976142 0.976142"/>
                <body name="link_5" pos="0.005 0 0">
                  <joint name="hinge_5" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                  <geom name="link_5_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.97838 0.97838"/>
                  <body name="link_6" pos="0.005 0 0">
                    <joint name="hinge_6" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                    <geom name="link_6_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.980752 0.980752"/>
                    <body name="link_7" pos="0.005 0 0">
                      <joint name="hinge_7" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                      <geom name="link_7_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.983101 0.983101"/>
                      <body name="link_8" pos="0.005 0 0">
                        <joint name="hinge_8" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                        <geom name="link_8_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.985317 0.985317"/>
                        <body name="link_9" pos="0.005 0 0">
                          <joint name="hinge_9" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                          <geom name="link_9_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.987339 0.987339"/>
                          <body name="link_10" pos="0.005 0 0">
                            <joint name="hinge_10" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                            <geom name="link_10_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.989141 0.989141"/>
                            <body name="link_11" pos="0.005 0 0">
                              <joint name="hinge_11" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                              <geom name="link_11_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.99072 0.99072"/>
                              <body name="link_12" pos="0.005 0 0">
                                <joint name="hinge_12" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                <geom name="link_12_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.992087 0.992087"/>
                                <body name="link_13" pos="0.005 0 0">
                                  <joint name="hinge_13" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                  <geom name="link_13_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.99326 0.99326"/>
                                  <body name="link_14" pos="0.005 0 0">
                                    <joint name="hinge_14" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                    <geom name="link_14_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.99426 0.99426"/>
                                    <body name="link_15" pos="0.005 0 0">
                                      <joint name="hinge_15" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                      <geom name="link_15_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.995109 0.995109"/>
                                      <body name="link_16" pos="0.005 0 0">
                                        <joint name="hinge_16" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                        <geom name="link_16_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.995826 0.995826"/>
                                        <body name="link_17" pos="0.005 0 0">
                                          <joint name="hinge_17" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                          <geom name="link_17_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.2" solimp="0.99643 0.99643" material="robot_tip"/>
                                          <site name="tip" class="robot" pos="0.005 0 0"/>
                                        </body>
                                      </body>
                                    </body>
                                  </body>
                                </body>
                              </body>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="wall_trunk_left">
      <geom name="wall_trunk_left_0" class="wall" size="0.002 0.0166854" pos="0.0166854 0.00725019 0" quat="0.707107 0 -0.707107 0"/>
    </body>
    <body name="wall_trunk_right">
      <geom name="wall_trunk_right_0" class="wall" size="0.002 0.0177569" pos="0.0177569 -0.00725019 0" quat="0.707107 0 -0.707107 0"/>
    </body>
    <body name="wall_main_outer">
      <geom name="wall_main_outer_0" class="wall" size="0.002 0.0238326" pos="0.0593463 -0.00725019 0" quat="0.707107 0 -0.707107 0"/>
    </body>
    <body name="wall_main_inner">
      <geom name="wall_main_inner_1" class="wall" size="0.000263889 0.000477109" pos="0.0531091 0.00551408 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="wall_main_inner_2" class="wall" size="0.000527778 0.000477109" pos="0.0540633 0.00577797 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="wall_main_inner_3" class="wall" size="0.000791667 0.000477109" pos="0.0550175 0.00604186 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="wall_main_inner_4" class="wall" size="0.00105556 0.000477109" pos="0.0559717 0.00630575 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="wall_main_inner_5" class="wall" size="0.00131944 0.000477109" pos="0.056926 0.00656964 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="wall_main_inner_6" class="wall" size="0.00158333 0.000477109" pos="0.0578802 0.00683352 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="wall_main_inner_7" class="wall" size="0.00184722 0.000477109" pos="0.0588344 0.00709741 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="wall_main_inner_8" class="wall" size="0.002 0.000477109" pos="0.0597886 0.00725019 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="wall_main_inner_9" class="wall" size="0.002 0.0114566" pos="0.0717223 0.00725019 0" quat="0.707107 0 -0.707107 0"/>
    </body>
    <body name="wall_branch_outer">
      <geom name="wall_branch_outer_0" class="wall" size="0.002 0.0225931" pos="0.05174 0.0204041 0" quat="0.707107 0.411685 -0.574905 0"/>
    </body>
    <body name="wall_branch_inner">
      <geom name="wall_branch_inner_1" class="wall" size="0.000263889 0.000477109" pos="0.0529951 0.00586897 0" quat="0.707107 0.411685 -0.574905 0"/>
      <geom name="wall_branch_inner_2" class="wall" size="0.000527778 0.000477109" pos="0.0539246 0.00620998 0" quat="0.707107 0.411685 -0.574905 0"/>
      <geom name="wall_branch_inner_3" class="wall" size="0.000791667 0.000477109" pos="0.054854 0.00655098 0" quat="0.707107 0.411685 -0.574905 0"/>
      <geom name="wall_branch_inner_4" class="wall" size="0.00105556 0.000477109" pos="0.0557835 0.00689198 0" quat="0.707107 0.411685 -0.574905 0"/>
      <geom name="wall_branch_inner_5" class="wall" size="0.00131944 0.000477109" pos="0.0567129 0.00723299 0" quat="0.707107 0.411685 -0.574905 0"/>
      <geom name="wall_branch_inner_6" class="wall" size="0.00158333 0.000477109" pos="0.0576424 0.00757399 0" quat="0.707107 0.411685 -0.574905 0"/>
      <geom name="wall_branch_inner_7" class="wall" size="0.00184722 0.000477109" pos="0.0585719 0.00791499 0" quat="0.707107 0.411685 -0.574905 0"/>
      <geom name="wall_branch_inner_8" class="wall" size="0.002 0.000477109" pos="0.0594366 0.00834634 0" quat="0.707107 0.411685 -0.574905 0"/>
      <geom name="wall_branch_inner_9" class="wall" size="0.002 0.0114393" pos="0.0691251 0.0152842 0" quat="0.707107 0.411685 -0.574905 0"/>
    </body>
    <body name="wall_main_cap">
      <geom name="wall_main_cap_0" class="wall" size="0.002 0.00525019" pos="0.0851789 0 0" quat="0.707107 0.707107 0 0"/>
    </body>
    <body name="wall_branch_cap">
      <geom name="wall_branch_cap_0" class="wall" size="0.002 0.00514226" pos="0.0758934 0.0289156 0" quat="0.707107 -0.574905 -0.411685 0"/>
    </body>
    <body name="wall_carina_tip">
      <geom name="wall_carina_tip" class="wall" size="0.0003" pos="0.052612 0.00555019 0" type="sphere"/>
    </body>
    <body name="sheath">
      <geom name="sheath_left" class="sheath" size="0.002 0.049" pos="-0.051 0.00325 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="entry_left" class="sheath" size="0.002 0.0020001" pos="-0.002 0.0052501 0" quat="0.707107 0.707107 0 0"/>
      <geom name="sheath_right" class="sheath" size="0.002 0.049" pos="-0.051 -0.00325 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="entry_right" class="sheath" size="0.002 0.0020001" pos="-0.002 -0.0052501 0" quat="0.707107 -0.707107 0 0"/>
    </body>
  </worldbody>

  <tendon>
    <fixed name="bend" springlength="0">
      <joint joint="hinge_15" coef="1"/>
      <joint joint="hinge_16" coef="1"/>
      <joint joint="hinge_17" coef="1"/>
    </fixed>
  </tendon>

  <actuator>
    <general name="insert" joint="insertion" ctrlrange="0 0.09" ctrllimited="true" forcelimited="true" forcerange="-0.1 0.1" input="pos" biastype="affine" gainprm="100" biasprm="0 -100"/>
    <general name="bend" tendon="bend" ctrlrange="-1.5708 1.5708" ctrllimited="true" forcelimited="true" forcerange="-0.0115192 0.0115192" input="pos" biastype="affine" gainprm="0.0266667" biasprm="0 -0.02"/>
  </actuator>
</mujoco>
