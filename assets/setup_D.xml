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
    <site name="goal" class="visual" size="0.00185661" pos="0.0305526 0.0105384 0" material="goal"/>
    <camera name="top" projection="orthographic" pos="0.0217926 0.00464063 1" fovy="0.0824154"/>
    <camera name="oblique" quat="0.956286 0.292434 0 0" pos="0.0217926 -0.0596434 0.085712"/>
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
      <geom name="wall_trunk_left_0" class="wall" size="0.002 0.00246316" pos="0.00251327 0.00724125 0" quat="0.707107 -0.0179998 -0.706878 0"/>
      <geom name="wall_trunk_left_1" class="wall" size="0.002 0.00246316" pos="0.0075333 0.00698543 0" quat="0.707107 -0.0539526 -0.705045 0"/>
      <geom name="wall_trunk_left_2" class="wall" size="0.002 0.00246316" pos="0.0125338 0.00647444 0" quat="0.707107 -0.0897657 -0.701386 0"/>
      <geom name="wall_trunk_left_3" class="wall" size="0.002 0.00188243" pos="0.0169303 0.00581257 0" quat="0.707107 -0.125346 -0.695908 0"/>
    </body>
    <body name="wall_trunk_right">
      <geom name="wall_trunk_right_0" class="wall" size="0.002 0.00240186" pos="0.00234517 -0.00737078 0" quat="0.707107 -0.0197132 -0.706832 0"/>
      <geom name="wall_trunk_right_1" class="wall" size="0.002 0.00240186" pos="0.00702821 -0.0076322 0" quat="0.707107 -0.0590782 -0.704634 0"/>
      <geom name="wall_trunk_right_2" class="wall" size="0.002 0.00240186" pos="0.0116894 -0.00815422 0" quat="0.707107 -0.0982596 -0.700246 0"/>
      <geom name="wall_trunk_right_3" class="wall" size="0.002 0.00240186" pos="0.0163143 -0.00893523 0" quat="0.707107 -0.137135 -0.693681 0"/>
    </body>
    <body name="wall_main_outer">
      <geom name="wall_main_outer_0" class="wall" size="0.002 0.00262896" pos="0.0211015 -0.0100346 0" quat="0.707107 -0.177391 -0.684494 0"/>
      <geom name="wall_main_outer_1" class="wall" size="0.002 0.00262896" pos="0.0260292 -0.0114734 0" quat="0.707107 -0.218815 -0.672399 0"/>
      <geom name="wall_main_outer_2" class="wall" size="0.002 0.00262896" pos="0.0308599 -0.0132102 0" quat="0.707107 -0.259424 -0.657799 0"/>
      <geom name="wall_main_outer_3" class="wall" size="0.002 0.00262896" pos="0.0355756 -0.0152384 0" quat="0.707107 -0.299067 -0.640749 0"/>
      <geom name="wall_main_outer_4" class="wall" size="0.002 0.00262896" pos="0.0401589 -0.0175505 0" quat="0.707107 -0.337597 -0.621312 0"/>
      <geom name="wall_main_outer_5" class="wall" size="0.002 0.00262896" pos="0.0445925 -0.0201378 0" quat="0.707107 -0.374868 -0.599561 0"/>
      <geom name="wall_main_outer_6" class="wall" size="0.002 0.00262896" pos="0.0488601 -0.0229908 0" quat="0.707107 -0.410744 -0.575577 0"/>
    </body>
    <body name="wall_main_inner">
      <geom name="wall_main_inner_1" class="wall" size="0.000395833 0.000439086" pos="0.0301851 0.000861761 0" quat="0.707107 -0.230022 -0.668648 0"/>
      <geom name="wall_main_inner_2" class="wall" size="0.000791667 0.000439086" pos="0.0311443 0.000950396 0" quat="0.707107 -0.230022 -0.668648 0"/>
      <geom name="wall_main_inner_3" class="wall" size="0.0011875 0.000439086" pos="0.0321035 0.00103903 0" quat="0.707107 -0.230022 -0.668648 0"/>
      <geom name="wall_main_inner_4" class="wall" size="0.00158333 0.000439086" pos="0.0330626 0.00112767 0" quat="0.707107 -0.230022 -0.668648 0"/>
      <geom name="wall_main_inner_5" class="wall" size="0.00197917 0.000439086" pos="0.0340218 0.0012163 0" quat="0.707107 -0.230022 -0.668648 0"/>
      <geom name="wall_main_inner_6" class="wall" size="0.002 0.000171226" pos="0.0346057 0.00103747 0" quat="0.707107 -0.230022 -0.668648 0"/>
      <geom name="wall_main_inner_7" class="wall" size="0.002 0.00280574" pos="0.0374719 -0.000124093 0" quat="0.707107 -0.268395 -0.65419 0"/>
      <geom name="wall_main_inner_8" class="wall" size="0.002 0.00280574" pos="0.0427033 -0.00244982 0" quat="0.707107 -0.305865 -0.637532 0"/>
      <geom name="wall_main_inner_9" class="wall" size="0.002 0.00280574" pos="0.0477911 -0.0050749 0" quat="0.707107 -0.342307 -0.618729 0"/>
      <geom name="wall_main_inner_10" class="wall" size="0.002 0.00280574" pos="0.0527182 -0.00799048 0" quat="0.707107 -0.377597 -0.597846 0"/>
      <geom name="wall_main_inner_11" class="wall" size="0.002 0.00280574" pos="0.057468 -0.0111868 0" quat="0.707107 -0.411618 -0.574953 0"/>
    </body>
    <body name="wall_branch_outer">
      <geom name="wall_branch_outer_0" class="wall" size="0.002 0.00221951" pos="0.0202072 0.0071811 0" quat="0.707107 0.542305 -0.453767 0"/>
      <geom name="wall_branch_outer_1" class="wall" size="0.002 0.00280024" pos="0.0231934 0.0110409 0" quat="0.707107 0.572046 -0.415648 0"/>
      <geom name="wall_branch_outer_2" class="wall" size="0.002 0.00280024" pos="0.0262503 0.0155655 0" quat="0.707107 0.599113 -0.375585 0"/>
      <geom name="wall_branch_outer_3" class="wall" size="0.002 0.00280024" pos="0.0289908 0.0202885 0" quat="0.707107 0.623378 -0.333766 0"/>
      <geom name="wall_branch_outer_4" class="wall" size="0.002 0.00280024" pos="0.0314021 0.0251877 0" quat="0.707107 0.644729 -0.290387 0"/>
      <geom name="wall_branch_outer_5" class="wall" size="0.002 0.00280024" pos="0.033473 0.0302402 0" quat="0.707107 0.663066 -0.24565 0"/>
    </body>
    <body name="wall_branch_inner">
      <geom name="wall_branch_inner_1" class="wall" size="0.000395833 0.000439086" pos="0.0299249 0.00172254 0" quat="0.707107 0.561947 -0.429203 0"/>
      <geom name="wall_branch_inner_2" class="wall" size="0.000791667 0.000439086" pos="0.0307725 0.00218017 0" quat="0.707107 0.561947 -0.429203 0"/>
      <geom name="wall_branch_inner_3" class="wall" size="0.0011875 0.000439086" pos="0.0316201 0.0026378 0" quat="0.707107 0.561947 -0.429203 0"/>
      <geom name="wall_branch_inner_4" class="wall" size="0.00158333 0.000439086" pos="0.0324677 0.00309543 0" quat="0.707107 0.561947 -0.429203 0"/>
      <geom name="wall_branch_inner_5" class="wall" size="0.00197917 0.000439086" pos="0.0333153 0.00355306 0" quat="0.707107 0.561947 -0.429203 0"/>
      <geom name="wall_branch_inner_6" class="wall" size="0.002 9.33347e-05" pos="0.033655 0.00396353 0" quat="0.707107 0.561947 -0.429203 0"/>
      <geom name="wall_branch_inner_7" class="wall" size="0.002 0.00272785" pos="0.0353041 0.0063994 0" quat="0.707107 0.586792 -0.394557 0"/>
      <geom name="wall_branch_inner_8" class="wall" size="0.002 0.00272785" pos="0.0382733 0.0111165 0" quat="0.707107 0.609503 -0.358477 0"/>
      <geom name="wall_branch_inner_9" class="wall" size="0.002 0.00272785" pos="0.0409529 0.0160039 0" quat="0.707107 0.629999 -0.321094 0"/>
      <geom name="wall_branch_inner_10" class="wall" size="0.002 0.00272785" pos="0.0433331 0.0210439 0" quat="0.707107 0.648204 -0.282544 0"/>
      <geom name="wall_branch_inner_11" class="wall" size="0.002 0.00272785" pos="0.0454052 0.0262183 0" quat="0.707107 0.664054 -0.242967 0"/>
    </body>
    <body name="wall_main_cap">
      <geom name="wall_main_cap_0" class="wall" size="0.002 0.0053046" pos="0.0569653 -0.019879 0" quat="0.707107 0.562776 -0.428116 0"/>
    </body>
    <body name="wall_branch_cap">
      <geom name="wall_branch_cap_0" class="wall" size="0.002 0.00429012" pos="0.0410231 0.0327173 0" quat="0.707107 -0.222837 -0.671076 0"/>
    </body>
    <body name="wall_carina_tip">
      <geom name="wall_carina_tip" class="wall" size="0.0003" pos="0.0293016 0.00106436 0" type="sphere"/>
    </body>
    <body name="sheath">
      <geom name="sheath_left" class="sheath" size="0.002 0.049" pos="-0.051 0.00325 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="entry_left" class="sheath" size="0.002 0.0020273" pos="-0.002 0.0052773 0" quat="0.707107 0.707107 0 0"/>
      <geom name="sheath_right" class="sheath" size="0.002 0.049" pos="-0.051 -0.00325 0" quat="0.707107 0 -0.707107 0"/>
      <geom name="entry_right" class="sheath" size="0.002 0.0020273" pos="-0.002 -0.0052773 0" quat="0.707107 -0.707107 0 0"/>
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
