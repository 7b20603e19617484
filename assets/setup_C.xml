<mujoco model="mjlumen">
  <compiler angle="radian"/>

  <option timestep="0.005" gravity="0 0 0" integrator="implicitfast" jacobian="dense"/>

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
    <geom name="wall_trunk_right_0" class="wall" size="0.002 0.00296835" pos="0.00301721 -0.00753552 0" quat="0.707107 0.0175965 -0.706888 0"/>
    <geom name="wall_trunk_right_1" class="wall" size="0.002 0.00296835" pos="0.00904414 -0.00723528 0" quat="0.707107 0.052746 -0.705137 0"/>
    <geom name="wall_trunk_right_2" class="wall" size="0.002 0.00296835" pos="0.0150487 -0.00663553 0" quat="0.707107 0.0877648 -0.701639 0"/>
    <geom name="wall_trunk_right_3" class="wall" size="0.002 0.00296835" pos="0.0210159 -0.00573778 0" quat="0.707107 0.122566 -0.696403 0"/>
    <geom name="wall_trunk_right_4" class="wall" size="0.002 0.00296835" pos="0.0269311 -0.00454423 0" quat="0.707107 0.157064 -0.689442 0"/>
    <geom name="wall_trunk_left_0" class="wall" size="0.002 0.00288074" pos="0.0028264 0.00768609 0" quat="0.707107 0.0188503 -0.706855 0"/>
    <geom name="wall_trunk_left_1" class="wall" size="0.002 0.00288074" pos="0.00847116 0.00798737 0" quat="0.707107 0.0564972 -0.704846 0"/>
    <geom name="wall_trunk_left_2" class="wall" size="0.002 0.00288074" pos="0.0140918 0.00858908 0" quat="0.707107 0.0939835 -0.700833 0"/>
    <geom name="wall_trunk_left_3" class="wall" size="0.002 0.00288074" pos="0.0196725 0.0094895 0" quat="0.707107 0.131203 -0.694828 0"/>
    <geom name="wall_trunk_left_4" class="wall" size="0.002 0.00288074" pos="0.0251972 0.0106861 0" quat="0.707107 0.168049 -0.686848 0"/>
    <geom name="wall_main_outer_0" class="wall" size="0.002 0.00324278" pos="0.0309873 0.0122885 0" quat="0.707107 0.206685 -0.676226 0"/>
    <geom name="wall_main_outer_1" class="wall" size="0.002 0.00324278" pos="0.0370134 0.01433 0" quat="0.707107 0.24688 -0.662609 0"/>
    <geom name="wall_main_outer_2" class="wall" size="0.002 0.00324278" pos="0.0429063 0.0167294 0" quat="0.707107 0.286185 -0.646605 0"/>
    <geom name="wall_main_outer_3" class="wall" size="0.002 0.00324278" pos="0.0486446 0.019478 0" quat="0.707107 0.32446 -0.628272 0"/>
    <geom name="wall_main_outer_4" class="wall" size="0.002 0.00324278" pos="0.0542077 0.0225658 0" quat="0.707107 0.361566 -0.607676 0"/>
    <geom name="wall_main_outer_5" class="wall" size="0.002 0.00324278" pos="0.0595756 0.0259818 0" quat="0.707107 0.397369 -0.584891 0"/>
    <geom name="wall_main_outer_6" class="wall" size="0.002 0.00324278" pos="0.0647288 0.0297137 0" quat="0.707107 0.431741 -0.56 0"/>
    <geom name="wall_main_inner_0" class="wall" size="0.002 0.00295493" pos="0.0488038 0.0026827 0" quat="0.707107 0.284626 -0.647293 0"/>
    <geom name="wall_main_inner_1" class="wall" size="0.002 0.00295493" pos="0.0542413 0.00523619 0" quat="0.707107 0.316338 -0.632401 0"/>
    <geom name="wall_main_inner_2" class="wall" size="0.002 0.00295493" pos="0.0595455 0.00805587 0" quat="0.707107 0.347272 -0.615956 0"/>
    <geom name="wall_main_inner_3" class="wall" size="0.002 0.00295493" pos="0.0647036 0.0111348 0" quat="0.707107 0.377354 -0.598 0"/>
    <geom name="wall_main_inner_4" class="wall" size="0.002 0.00295493" pos="0.0697029 0.0144654 0" quat="0.707107 0.40651 -0.578575 0"/>
    <geom name="wall_main_inner_5" class="wall" size="0.002 0.00295493" pos="0.074531 0.0180396 0" quat="0.707107 0.434668 -0.557731 0"/>
    <geom name="wall_branch_outer_0" class="wall" size="0.002 0.00211262" pos="0.0303509 -0.0046776 0" quat="0.707107 -0.322066 -0.629502 0"/>
    <geom name="wall_branch_outer_1" class="wall" size="0.002 0.00211262" pos="0.0343372 -0.00651191 0" quat="0.707107 -0.268594 -0.654108 0"/>
    <geom name="wall_branch_outer_2" class="wall" size="0.002 0.00211262" pos="0.0384622 -0.00800832 0" quat="0.707107 -0.213261 -0.674181 0"/>
    <geom name="wall_branch_outer_3" class="wall" size="0.002 0.00211262" pos="0.0426974 -0.00915646 0" quat="0.707107 -0.15645 -0.689582 0"/>
    <geom name="wall_branch_outer_4" class="wall" size="0.002 0.00211262" pos="0.0470134 -0.00994838 0" quat="0.707107 -0.0985543 -0.700205 0"/>
    <geom name="wall_branch_outer_5" class="wall" size="0.002 0.00211262" pos="0.0513804 -0.0103786 0" quat="0.707107 -0.0399761 -0.705976 0"/>
    <geom name="wall_branch_outer_6" class="wall" size="0.002 0.00211262" pos="0.0557679 -0.0104441 0" quat="0.707107 0.0188791 -0.706855 0"/>
    <geom name="wall_branch_outer_7" class="wall" size="0.002 0.00211262" pos="0.0601458 -0.0101445 0" quat="0.707107 0.0776034 -0.702835 0"/>
    <geom name="wall_branch_outer_8" class="wall" size="0.002 0.00211262" pos="0.0644835 -0.00948178 0" quat="0.707107 0.13579 -0.693946 0"/>
    <geom name="wall_branch_outer_9" class="wall" size="0.002 0.00211262" pos="0.0687511 -0.0084606 0" quat="0.707107 0.193036 -0.680248 0"/>
    <geom name="wall_branch_outer_10" class="wall" size="0.002 0.00211262" pos="0.0729189 -0.00708803 0" quat="0.707107 0.248944 -0.661836 0"/>
    <geom name="wall_branch_outer_11" class="wall" size="0.002 0.00211262" pos="0.0769582 -0.00537356 0" quat="0.707107 0.303127 -0.638838 0"/>
    <geom name="wall_branch_inner_0" class="wall" size="0.002 0.00178179" pos="0.0474119 0.00496382 0" quat="0.707107 -0.129543 -0.695139 0"/>
    <geom name="wall_branch_inner_1" class="wall" size="0.002 0.00178179" pos="0.0507607 0.0044931 0" quat="0.707107 -0.0671118 -0.703915 0"/>
    <geom name="wall_branch_inner_2" class="wall" size="0.002 0.00178179" pos="0.0541381 0.00432254 0" quat="0.707107 -0.00414718 -0.707095 0"/>
    <geom name="wall_branch_inner_3" class="wall" size="0.002 0.00178179" pos="0.0575172 0.00445348 0" quat="0.707107 0.0588504 -0.704654 0"/>
    <geom name="wall_branch_inner_4" class="wall" size="0.002 0.00178179" pos="0.0608713 0.00488488 0" quat="0.707107 0.12138 -0.696611 0"/>
    <geom name="wall_branch_inner_5" class="wall" size="0.002 0.00178179" pos="0.0641737 0.00561331 0" quat="0.707107 0.182945 -0.683031 0"/>
    <geom name="wall_branch_inner_6" class="wall" size="0.002 0.00178179" pos="0.067398 0.006633 0" quat="0.707107 0.243056 -0.664021 0"/>
    <geom name="wall_branch_inner_7" class="wall" size="0.002 0.00178179" pos="0.0705187 0.00793581 0" quat="0.707107 0.301234 -0.639733 0"/>
    <geom name="wall_main_cap_0" class="wall" size="0.002 0.00561001" pos="0.0736218 0.0270398 0" quat="0.707107 -0.546791 -0.448352 0"/>
    <geom name="wall_branch_cap_0" class="wall" size="0.002 0.00539452" pos="0.0772658 0.00304405 0" quat="0.707107 0.625668 0.329454 0"/>
    <geom name="sheath_left" class="sheath" size="0.002 0.049" pos="-0.051 0.00325 0" quat="0.707107 0 -0.707107 0"/>
    <geom name="entry_left" class="sheath" size="0.002 0.00218" pos="-0.002 0.00543 0" quat="0.707107 0.707107 0 0"/>
    <geom name="sheath_right" class="sheath" size="0.002 0.049" pos="-0.051 -0.00325 0" quat="0.707107 0 -0.707107 0"/>
    <geom name="entry_right" class="sheath" size="0.002 0.00218" pos="-0.002 -0.00543 0" quat="0.707107 -0.707107 0 0"/>
    <site name="goal" class="visual" size="0.0019635" pos="0.0547688 -0.00311053 0" material="goal"/>
    <camera name="top" projection="orthographic" pos="0.0315048 0.0108043 1" fovy="0.104171"/>
    <camera name="oblique" quat="0.956286 0.292434 0 0" pos="0.0315048 -0.0704488 0.108337"/>
    <light name="top" castshadow="false" pos="0 0 1" diffuse="0.3 0.3 0.3" type="directional"/>
    <body name="carriage" pos="-0.09 0 0">
      <joint name="insertion" type="slide" range="0 0.09" armature="0.00025" damping="0.5" axis="1 0 0" limited="true"/>
      <geom name="carriage_marker" class="visual" size="0.001" mass="1e-05" material="sheath"/>
      <body name="link_0">
        <joint name="hinge_0" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
        <geom name="link_0_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.991764 0.991764"/>
        <site name="link_0_center" class="robot" pos="0.0025 0 0"/>
        <body name="link_1" pos="0.005 0 0">
          <joint name="hinge_1" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
          <geom name="link_1_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.991812 0.991812"/>
          <site name="link_1_center" class="robot" pos="0.0025 0 0"/>
          <body name="link_2" pos="0.005 0 0">
            <joint name="hinge_2" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
            <geom name="link_2_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.99193 0.99193"/>
            <site name="link_2_center" class="robot" pos="0.0025 0 0"/>
            <body name="link_3" pos="0.005 0 0">
              <joint name="hinge_3" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
              <geom name="link_3_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.992133 0.992133"/>
              <site name="link_3_center" class="robot" pos="0.0025 0 0"/>
              <body name="link_4" pos="0.005 0 0">
                <joint name="hinge_4" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                <geom name="link_4_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.992424 0.992424"/>
                <site name="link_4_center" class="robot" pos="0.0025 0 0"/>
                <body name="link_5" pos="0.005 0 0">
                  <joint name="hinge_5" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                  <geom name="link_5_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.992795 0.992795"/>
                  <site name="link_5_center" class="robot" pos="0.0025 0 0"/>
                  <body name="link_6" pos="0.005 0 0">
                    <joint name="hinge_6" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                    <geom name="link_6_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.993229 0.993229"/>
                    <site name="link_6_center" class="robot" pos="0.0025 0 0"/>
                    <body name="link_7" pos="0.005 0 0">
                      <joint name="hinge_7" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                      <geom name="link_7_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.99371 0.99371"/>
                      <site name="link_7_center" class="robot" pos="0.0025 0 0"/>
                      <body name="link_8" pos="0.005 0 0">
                        <joint name="hinge_8" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                        <geom name="link_8_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.994217 0.994217"/>
                        <site name="link_8_center" class="robot" pos="0.0025 0 0"/>
                        <body name="link_9" pos="0.005 0 0">
                          <joint name="hinge_9" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                          <geom name="link_9_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.994735 0.994735"/>
                          <site name="link_9_center" class="robot" pos="0.0025 0 0"/>
                          <body name="link_10" pos="0.005 0 0">
                            <joint name="hinge_10" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                            <geom name="link_10_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.995247 0.995247"/>
                            <site name="link_10_center" class="robot" pos="0.0025 0 0"/>
                            <body name="link_11" pos="0.005 0 0">
                              <joint name="hinge_11" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                              <geom name="link_11_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.995743 0.995743"/>
                              <site name="link_11_center" class="robot" pos="0.0025 0 0"/>
                              <body name="link_12" pos="0.005 0 0">
                                <joint name="hinge_12" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                <geom name="link_12_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.996212 0.996212"/>
                                <site name="link_12_center" class="robot" pos="0.0025 0 0"/>
                                <body name="link_13" pos="0.005 0 0">
                                  <joint name="hinge_13" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                  <geom name="link_13_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.996648 0.996648"/>
                                  <site name="link_13_center" class="robot" pos="0.0025 0 0"/>
                                  <body name="link_14" pos="0.005 0 0">
                                    <joint name="hinge_14" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                    <geom name="link_14_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.997048 0.997048"/>
                                    <site name="link_14_center" class="robot" pos="0.0025 0 0"/>
                                    <body name="link_15" pos="0.005 0 0">
                                      <joint name="hinge_15" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                      <geom name="link_15_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.997409 0.997409"/>
                                      <site name="link_15_center" class="robot" pos="0.0025 0 0"/>
                                      <body name="link_16" pos="0.005 0 0">
                                        <joint name="hinge_16" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                        <geom name="link_16_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.997732 0.997732"/>
                                        <site name="link_16_center" class="robot" pos="0.0025 0 0"/>
                                        <body name="link_17" pos="0.005 0 0">
                                          <joint name="hinge_17" class="robot" stiffness="0.02" range="-0.785398 0.785398" armature="5e-06" damping="0.001"/>
                                          <geom name="link_17_geom" class="robot" size="0.001 0.0025" pos="0.0025 0 0" quat="0.707107 0 -0.707107 0" solref="0.01 1.5" solimp="0.998017 0.998017" material="robot_tip"/>
                                          <site name="link_17_center" class="robot" pos="0.0025 0 0"/>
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
    <general name="bend" tendon="bend" ctrlrange="-1.5708 1.5708" ctrllimited="true" forcelimited="true" forcerange="-0.015708 0.015708" input="pos" biastype="affine" gainprm="0.0266667" biasprm="0 -0.02"/>
  </actuator>
</mujoco>
